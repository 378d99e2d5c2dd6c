#include "depth/depth_sampling.h"

#include <gtest/gtest.h>

#include <cmath>

#include "camera/camera_factory.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

cv::Mat flat(float d) { return cv::Mat(48, 64, CV_32FC1, cv::Scalar(d)); }

TEST(DepthSampling, AFlatSurfaceGivesItsDepth) {
  EXPECT_FLOAT_EQ(sample_valid_depth(flat(1.5f), {30.2f, 20.7f}, DepthValidity()), 1.5f);
}

TEST(DepthSampling, ByDefaultOnlyThePixelItselfMustHoldAMeasurement) {
  cv::Mat d = flat(2.0f);
  d.at<float>(20, 31) = 0.0f;
  d.colRange(33, 64).setTo(1.0f);
  EXPECT_FLOAT_EQ(sample_valid_depth(d, {30.0f, 20.0f}, DepthValidity()), 2.0f);
  EXPECT_EQ(sample_valid_depth(d, {31.0f, 20.0f}, DepthValidity()), 0.0f);
}

TEST(DepthSampling, HolesEdgesRangeAndTheBorderGiveNoDepth) {
  DepthValidity v;
  v.min_depth_m = 0.5;
  v.max_depth_m = 4.0;
  v.edge_radius_px = 2;
  cv::Mat d = flat(2.0f);
  d.at<float>(20, 32) = 0.0f;  // a hole two pixels from (30, 20)
  EXPECT_EQ(sample_valid_depth(d, {30.0f, 20.0f}, v), 0.0f);
  EXPECT_FLOAT_EQ(sample_valid_depth(d, {27.0f, 20.0f}, v), 2.0f);  // three pixels away: valid
  cv::Mat edge = flat(2.0f);
  edge.colRange(40, 64).setTo(1.0f);  // an occluding edge at column 40
  EXPECT_EQ(sample_valid_depth(edge, {39.0f, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(edge, {41.0f, 20.0f}, v), 0.0f);
  EXPECT_FLOAT_EQ(sample_valid_depth(edge, {44.0f, 20.0f}, v), 1.0f);
  // A slanted plane (inverse depth linear in u), 4 % deeper per pixel, is not an edge.
  cv::Mat slope = flat(2.0f);
  for (int c = 0; c < slope.cols; ++c) slope.col(c).setTo(static_cast<float>(1.0 / (0.8 - 0.01 * c)));
  EXPECT_NEAR(sample_valid_depth(slope, {10.0f, 20.0f}, v), 1.0 / 0.7, 1e-5);
  v.edge_radius_px = 3;
  EXPECT_GT(sample_valid_depth(slope, {10.0f, 20.0f}, v), 0.0f);
  v.edge_radius_px = 2;
  // A step of 6 % of the depth is an edge.
  cv::Mat step = flat(2.0f);
  step.colRange(32, 64).setTo(2.12f);
  EXPECT_EQ(sample_valid_depth(step, {31.0f, 20.0f}, v), 0.0f);
  EXPECT_FLOAT_EQ(sample_valid_depth(step, {28.0f, 20.0f}, v), 2.0f);
  EXPECT_EQ(sample_valid_depth(flat(4.5f), {30.0f, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(flat(0.3f), {30.0f, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(flat(2.0f), {-1.0f, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(flat(2.0f), {64.0f, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(flat(2.0f), {NAN, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(cv::Mat(), {30.0f, 20.0f}, v), 0.0f);
  EXPECT_EQ(sample_valid_depth(cv::Mat(48, 64, CV_16UC1, cv::Scalar(2)), {30.0f, 20.0f}, v), 0.0f);
}

TEST(DepthSampling, ADepthImageOfATurnedCameraIsReadWhereTheRayWasThen) {
  auto model = make_camera_model("pinhole-radtan", 640, 480, {500.0, 500.0, 319.5, 239.5}, {});
  // The depth image: a wall at z = 2 m in front of the camera at the depth image's time, with a
  // step to 1 m on its left third, so reading at the wrong place gives the wrong surface.
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(2.0f));
  depth.colRange(0, 200).setTo(1.0f);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.0, 0.03, 0.0));  // 1.7 deg about y
  DepthValidity v;
  for (const Eigen::Vector2f& uv : {Eigen::Vector2f(220.0f, 240.0f), Eigen::Vector2f(320.0f, 100.0f),
                                   Eigen::Vector2f(600.0f, 400.0f)}) {
    Eigen::Vector3d f;
    ASSERT_TRUE(model->unproject(uv.cast<double>(), &f));
    const Eigen::Vector3d f_d = R * f;
    Eigen::Vector2d uv_d;
    ASSERT_TRUE(model->project(f_d, &uv_d));
    const double z_d = uv_d.x() < 200.0 ? 1.0 : 2.0;
    // The point: range z_d / (f_d.z / |f_d|) along the ray; its z in the image's frame.
    const double expected = z_d / (f_d.z() / f_d.norm()) * f.z() / f.norm();
    EXPECT_NEAR(sample_valid_depth(depth, *model, R, uv, v), expected, 1e-5) << uv.transpose();
  }
  // A pixel whose surface differs between the two times: the near wall where the colour image
  // sees it, the far wall where its ray was at the depth image's time.
  Eigen::Vector3d f;
  ASSERT_TRUE(model->unproject(Eigen::Vector2d(195.0, 240.0), &f));
  Eigen::Vector2d uv_d;
  ASSERT_TRUE(model->project(R * f, &uv_d));
  ASSERT_GT(uv_d.x(), 205.0);  // the ray was on the far wall at the depth image's time
  EXPECT_FLOAT_EQ(sample_valid_depth(depth, {195.0f, 240.0f}, v), 1.0f);  // uncompensated: wrong
  EXPECT_NEAR(sample_valid_depth(depth, *model, R, {195.0f, 240.0f}, v), 2.0, 0.02);  // 2 m on the depth camera's axis
  // The identity is the plain lookup.
  EXPECT_EQ(sample_valid_depth(depth, *model, Eigen::Matrix3d::Identity(), {100.0f, 50.0f}, v), 1.0f);
}

TEST(DepthSampling, TheDepthImageRotationScalesTheLastTurnByTheTimeOffset) {
  const Eigen::Vector3d phi(0.02, -0.05, 0.01);
  const Eigen::Matrix3d R = so3_exp(phi);
  EXPECT_TRUE(depth_image_rotation(R, 0.033, 0.0).isIdentity(1e-12));
  EXPECT_TRUE(depth_image_rotation(R, 0.0, 0.01).isIdentity(1e-12));
  EXPECT_TRUE(depth_image_rotation(R, 0.04, 0.04).isApprox(R, 1e-12));
  EXPECT_TRUE(so3_log(depth_image_rotation(R, 0.04, 0.01)).isApprox(0.25 * phi, 1e-12));
  EXPECT_TRUE(so3_log(depth_image_rotation(R, 0.04, -0.02)).isApprox(-0.5 * phi, 1e-12));
}

}  // namespace
}  // namespace geoflow
