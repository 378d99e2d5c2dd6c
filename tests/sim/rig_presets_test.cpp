#include "sim/rig_presets.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "geometry/so3.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d optical_axis_b(const Rig& rig, std::size_t k) {
  return rig.T_b_c(k).rotation().col(2);
}

void expect_valid_rig(const Rig& rig, std::size_t cameras, const std::string& type, int width,
                      int height) {
  ASSERT_EQ(rig.size(), cameras);
  for (std::size_t k = 0; k < rig.size(); ++k) {
    EXPECT_EQ(rig.camera(k).name, "cam" + std::to_string(k));
    EXPECT_EQ(rig.model(k).type_name(), type);
    EXPECT_EQ(rig.model(k).width(), width);
    EXPECT_EQ(rig.model(k).height(), height);
    const Eigen::Matrix3d R = rig.T_b_c(k).rotation();
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT(rig.T_b_c(k).translation().norm(), 0.2);  // a compact rig
    // A point 4 m along the optical axis projects near the principal point.
    const Eigen::Vector3d p_w = rig.T_b_c(k) * Eigen::Vector3d(0, 0, 4.0);
    Eigen::Vector2d uv;
    ASSERT_TRUE(rig.project(k, SE3(), p_w, &uv));
    const std::vector<double> intr = rig.model(k).intrinsics();
    EXPECT_NEAR(uv.x(), intr[2], 1e-6);
    EXPECT_NEAR(uv.y(), intr[3], 1e-6);
  }
}

TEST(RigPresetsTest, MountRotationConvention) {
  const Eigen::Matrix3d R = camera_mount_rotation(0.0);
  // Camera z = body x (forward), camera x = body -y (right), camera y = body -z (down).
  EXPECT_NEAR((R.col(2) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((R.col(0) + Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((R.col(1) + Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  for (double yaw : {-2.0, -0.5, 0.3, 1.7}) {
    for (double pitch : {-0.4, 0.0, 0.6}) {
      const Eigen::Matrix3d M = camera_mount_rotation(yaw, pitch);
      const Eigen::Vector3d axis(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                                 std::sin(pitch));
      EXPECT_NEAR((M.col(2) - axis).norm(), 0.0, 1e-12);
      EXPECT_NEAR(M.col(0).z(), 0.0, 1e-12);  // no roll: image rows stay horizontal
      EXPECT_LT(M.col(1).z(), 0.0);           // image y points downwards
    }
  }
}

TEST(RigPresetsTest, MonoAndStereo) {
  const Rig mono = make_mono_pinhole_rig();
  expect_valid_rig(mono, 1, "pinhole-radtan", 752, 480);
  EXPECT_NEAR((optical_axis_b(mono, 0) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(mono.model(0).intrinsics()[0], 458.654, 1e-9);

  const Rig stereo = make_stereo_pinhole_rig();
  expect_valid_rig(stereo, 2, "pinhole-radtan", 752, 480);
  const SE3 T_c0_c1 = stereo.T_b_c(0).inverse() * stereo.T_b_c(1);
  // cam1 is 11 cm along cam0's x (to the right), parallel.
  EXPECT_NEAR((T_c0_c1.translation() - Eigen::Vector3d(0.11, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(so3_log(T_c0_c1.rotation()).norm(), 0.0, 1e-12);
  // Disparity of a point 10 m ahead (relative to each principal point) ~ fx * B / Z.
  Eigen::Vector2d uv0, uv1;
  const Eigen::Vector3d p = stereo.T_b_c(0) * Eigen::Vector3d(0.055, 0.0, 10.0);
  ASSERT_TRUE(stereo.project(0, SE3(), p, &uv0));
  ASSERT_TRUE(stereo.project(1, SE3(), p, &uv1));
  const double cx0 = stereo.model(0).intrinsics()[2], cx1 = stereo.model(1).intrinsics()[2];
  EXPECT_NEAR((uv0.x() - cx0) - (uv1.x() - cx1), 458.0 * 0.11 / 10.0, 0.05);
}

TEST(RigPresetsTest, Rig3FisheyeCoversTheHorizon) {
  const Rig rig = make_rig3_fisheye();
  expect_valid_rig(rig, 3, "kannala-brandt", 640, 480);
  EXPECT_NEAR((optical_axis_b(rig, 0) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((optical_axis_b(rig, 1) - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((optical_axis_b(rig, 2) + Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(rig.model(k).max_half_fov(), 95.0 * kPi / 180.0, 1e-9);
    // A horizontal ray 94 deg off axis is still inside the image: the circle fits the width.
    for (double side : {-1.0, 1.0}) {
      const double a = side * 94.0 * kPi / 180.0;
      Eigen::Vector2d uv;
      ASSERT_TRUE(rig.model(k).project(Eigen::Vector3d(std::sin(a), 0, std::cos(a)), &uv));
      EXPECT_TRUE(rig.model(k).in_image(uv)) << "camera " << k << " uv " << uv.transpose();
      EXPECT_GT(std::abs(uv.x() - rig.model(k).intrinsics()[2]), 290.0);
    }
  }
  // Every horizontal direction around the body is seen by at least two cameras except near
  // the back, where the left and right fisheyes meet.
  for (int deg = 0; deg < 360; deg += 5) {
    const double a = deg * kPi / 180.0;
    const Eigen::Vector3d p_w(6.0 * std::cos(a), 6.0 * std::sin(a), 0.3);
    int seen = 0;
    for (std::size_t k = 0; k < rig.size(); ++k) {
      Eigen::Vector2d uv;
      if (rig.project(k, SE3(), p_w, &uv) && rig.model(k).in_image(uv)) ++seen;
    }
    EXPECT_GE(seen, 1) << "direction " << deg << " deg";
    if (deg <= 80 || deg >= 280) {
      EXPECT_GE(seen, 2) << "direction " << deg << " deg";
    }
  }
}

TEST(RigPresetsTest, Rig5Pinhole) {
  const Rig rig = make_rig5_pinhole();
  expect_valid_rig(rig, 5, "pinhole-radtan", 720, 540);
  EXPECT_NEAR((optical_axis_b(rig, 0) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((optical_axis_b(rig, 1) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((optical_axis_b(rig, 2) - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((optical_axis_b(rig, 3) + Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((optical_axis_b(rig, 4) - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  const SE3 T_c0_c1 = rig.T_b_c(0).inverse() * rig.T_b_c(1);
  EXPECT_NEAR((T_c0_c1.translation() - Eigen::Vector3d(0.11, 0, 0)).norm(), 0.0, 1e-12);
  // Horizontal field of view about 90 deg per camera.
  const double fx = rig.model(0).intrinsics()[0];
  EXPECT_NEAR(2.0 * std::atan(360.0 / fx) * 180.0 / kPi, 91.6, 1.0);
}

}  // namespace
}  // namespace geoflow
