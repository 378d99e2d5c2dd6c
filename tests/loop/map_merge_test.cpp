// merge_transform: the transform between two maps' frames from a verified keyframe pose; with
// gravity-aligned maps the tilt is dropped (yaw and translation kept) or refused beyond the limit.
#include "loop/map_merge.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace geoflow {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

SE3 pose(double yaw, double tilt, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()));
  return SE3(q, t);
}

TEST(MapMerge, TransformPutsTheQueryWhereItWasVerified) {
  const SE3 T_new_query = pose(0.3, 0.1, Eigen::Vector3d(1.0, 2.0, 0.5));
  const SE3 T_old_new = pose(100.0 * kDeg, 0.0, Eigen::Vector3d(-3.0, 0.5, 0.2));
  const SE3 T_old_query = T_old_new * T_new_query;
  MapMergeOptions options;
  SE3 T;
  double tilt = 1.0;
  ASSERT_TRUE(merge_transform(T_old_query, T_new_query, options, &T, &tilt));
  EXPECT_LT(tilt, 1e-9);
  EXPECT_LT((T.translation() - T_old_new.translation()).norm(), 1e-9);
  EXPECT_LT(Eigen::AngleAxisd(T.rotation().transpose() * T_old_new.rotation()).angle(), 1e-9);
}

TEST(MapMerge, GravityAlignedMapsKeepYawAndDropOrRefuseTilt) {
  const SE3 T_new_query = pose(-0.4, 0.0, Eigen::Vector3d(0.5, -1.0, 1.5));
  MapMergeOptions options;  // inertial, 3 deg
  SE3 T;
  double tilt = 0.0;
  // 2 deg of tilt: dropped; what is applied turns about gravity only, and the query's position
  // lands exactly where it was verified.
  const SE3 small = pose(50.0 * kDeg, 2.0 * kDeg, Eigen::Vector3d(1.0, 1.0, 0.0)) * T_new_query;
  ASSERT_TRUE(merge_transform(small, T_new_query, options, &T, &tilt));
  EXPECT_NEAR(tilt, 2.0 * kDeg, 1e-6);
  EXPECT_LT(((T.rotation() * Eigen::Vector3d::UnitZ()) - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  EXPECT_NEAR(std::atan2(T.rotation()(1, 0), T.rotation()(0, 0)), 50.0 * kDeg, 0.5 * kDeg);
  EXPECT_LT(((T * T_new_query).translation() - small.translation()).norm(), 1e-9);
  // 5 deg: refused.
  const SE3 large = pose(50.0 * kDeg, 5.0 * kDeg, Eigen::Vector3d::Zero()) * T_new_query;
  EXPECT_FALSE(merge_transform(large, T_new_query, options, &T, &tilt));
  EXPECT_NEAR(tilt, 5.0 * kDeg, 1e-6);
  // Without the IMU (inertial false) the full 6-DoF transform is applied.
  options.inertial = false;
  ASSERT_TRUE(merge_transform(large, T_new_query, options, &T, &tilt));
  EXPECT_LT(((T * T_new_query).rotation() - large.rotation()).norm(), 1e-9);
}

}  // namespace
}  // namespace geoflow
