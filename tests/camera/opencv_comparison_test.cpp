// Our models against OpenCV's implementations of the same formulas (cv::projectPoints,
// cv::fisheye::projectPoints and their undistortion), for points in front of the camera.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "camera_fixtures.h"

namespace geoflow {
namespace {

using namespace testing_cameras;

cv::Matx33d camera_matrix(double fx, double fy, double cx, double cy) {
  return cv::Matx33d(fx, 0, cx, 0, fy, cy, 0, 0, 1);
}

// Points with z > 0 inside the camera's field of view (and within max_angle of the axis).
std::vector<cv::Point3d> points_in_front(const CameraModel& cam, double max_angle, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = (0.3 + 0.02 * i) * random_direction(rng, std::min(max_angle, cam.max_half_fov() * 0.999));
    points.emplace_back(p.x(), p.y(), p.z());
  }
  points.emplace_back(0.0, 0.0, 1.0);
  return points;
}

TEST(OpenCvComparison, PinholeRadtanMatchesProjectPoints) {
  for (const PinholeRadtanCamera& cam : {euroc_cam0(), strong_radtan()}) {
    const std::vector<cv::Point3d> points = points_in_front(cam, M_PI / 2, 1);
    std::vector<cv::Point2d> expected;
    cv::Mat jacobian;
    const std::vector<double> dist = cam.distortion();
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                      camera_matrix(cam.fx(), cam.fy(), cam.cx(), cam.cy()), dist, expected, jacobian);
    ASSERT_EQ(jacobian.cols, 10 + static_cast<int>(dist.size()));
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p(points[i].x, points[i].y, points[i].z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.project(p, &uv, &J));
      EXPECT_NEAR(uv.x(), expected[i].x, 1e-9);
      EXPECT_NEAR(uv.y(), expected[i].y, 1e-9);
      // With rvec = tvec = 0, OpenCV's d uv / d tvec (columns 3..5) is d uv / d p_c.
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(J(r, c), jacobian.at<double>(2 * static_cast<int>(i) + r, 3 + c), 1e-7 * std::max(1.0, std::abs(J(r, c))));
        }
      }
    }
  }
}

TEST(OpenCvComparison, PinholeRadtanUnprojectMatchesIterativeUndistortPoints) {
  const PinholeRadtanCamera cam = euroc_cam0();
  std::vector<cv::Point2d> pixels;
  for (const Eigen::Vector2d& uv : image_grid(cam.width(), cam.height(), 32)) pixels.emplace_back(uv.x(), uv.y());
  std::vector<cv::Point2d> normalised;
  cv::undistortPoints(pixels, normalised, camera_matrix(cam.fx(), cam.fy(), cam.cx(), cam.cy()), cam.distortion(),
                      cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-15));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    Eigen::Vector3d bearing;
    ASSERT_TRUE(cam.unproject(Eigen::Vector2d(pixels[i].x, pixels[i].y), &bearing));
    // OpenCV's fixed-point iteration converges more slowly; compare at the 1e-6 px level.
    EXPECT_NEAR(bearing.x() / bearing.z(), normalised[i].x, 1e-6 / cam.fx());
    EXPECT_NEAR(bearing.y() / bearing.z(), normalised[i].y, 1e-6 / cam.fy());
  }
}

TEST(OpenCvComparison, KannalaBrandtMatchesFisheyeProjectPoints) {
  for (const KannalaBrandtCamera& cam : {t265_fisheye(), fisheye_190()}) {
    // OpenCV's fisheye works on x/z, so only z > 0 (theta < 90 deg) is comparable.
    const std::vector<cv::Point3d> points = points_in_front(cam, deg(88.0), 2);
    std::vector<cv::Point2d> expected;
    cv::Mat jacobian;
    const std::vector<double> k = cam.distortion();
    cv::fisheye::projectPoints(points, expected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                               camera_matrix(cam.fx(), cam.fy(), cam.cx(), cam.cy()), cv::Vec4d(k[0], k[1], k[2], k[3]),
                               0.0, jacobian);
    ASSERT_EQ(jacobian.cols, 15);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p(points[i].x, points[i].y, points[i].z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.project(p, &uv, &J));
      EXPECT_NEAR(uv.x(), expected[i].x, 1e-8);
      EXPECT_NEAR(uv.y(), expected[i].y, 1e-8);
      // Columns: fx fy cx cy k1..k4 (8), rvec (3), tvec (3), alpha.
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(J(r, c), jacobian.at<double>(2 * static_cast<int>(i) + r, 11 + c), 1e-6 * std::max(1.0, std::abs(J(r, c))))
              << "point " << p.transpose();
        }
      }
    }
  }
}

TEST(OpenCvComparison, KannalaBrandtUnprojectMatchesFisheyeUndistortPoints) {
  const KannalaBrandtCamera cam = t265_fisheye();
  std::vector<cv::Point2d> pixels;
  std::vector<Eigen::Vector3d> bearings;
  for (const Eigen::Vector2d& uv : image_grid(cam.width(), cam.height(), 32)) {
    Eigen::Vector3d b;
    ASSERT_TRUE(cam.unproject(uv, &b));
    if (b.z() < 0.2) continue;  // OpenCV returns x/z, meaningless beyond ~80 deg
    pixels.emplace_back(uv.x(), uv.y());
    bearings.push_back(b);
  }
  ASSERT_GT(pixels.size(), 200u);
  const std::vector<double> k = cam.distortion();
  std::vector<cv::Point2d> normalised;
  cv::fisheye::undistortPoints(pixels, normalised, camera_matrix(cam.fx(), cam.fy(), cam.cx(), cam.cy()),
                               cv::Vec4d(k[0], k[1], k[2], k[3]), cv::noArray(), cv::noArray(),
                               cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-14));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    EXPECT_NEAR(bearings[i].x() / bearings[i].z(), normalised[i].x, 1e-8);
    EXPECT_NEAR(bearings[i].y() / bearings[i].z(), normalised[i].y, 1e-8);
  }
}

}  // namespace
}  // namespace geoflow
