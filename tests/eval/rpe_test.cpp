#include "eval/rpe.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

// Straight line along x with 0.125 m steps (exact in binary, so 8 steps are exactly 1 m).
std::vector<SE3> line_trajectory(int n, double step = 0.125) {
  std::vector<SE3> out;
  for (int i = 0; i < n; ++i) out.emplace_back(Eigen::Matrix3d::Identity(), Eigen::Vector3d(step * i, 0, 0));
  return out;
}

TEST(Rpe, IdenticalTrajectoriesGiveZero) {
  const auto gt = line_trajectory(100);
  const auto r = compute_rpe(gt, gt, {1.0, 2.0});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].translation_m.count, 100u - 8u);
  EXPECT_EQ(r[1].translation_m.count, 100u - 16u);
  EXPECT_EQ(r[0].translation_m.max, 0.0);
  EXPECT_EQ(r[0].rotation_deg.max, 0.0);
  EXPECT_DOUBLE_EQ(r[0].length_m, 1.0);
}

TEST(Rpe, ScaleDriftGivesKnownTranslationError) {
  const auto gt = line_trajectory(100);
  const auto est = line_trajectory(100, 0.125 * 1.1);
  const auto r = compute_rpe(est, gt, {1.0, 4.0});
  EXPECT_NEAR(r[0].translation_m.rmse, 0.1, 1e-12);
  EXPECT_NEAR(r[0].translation_m.max, 0.1, 1e-12);
  EXPECT_NEAR(r[1].translation_m.mean, 0.4, 1e-12);
  // The right scale removes it.
  EXPECT_LT(compute_rpe(est, gt, {1.0}, 1.0 / 1.1)[0].translation_m.max, 1e-12);
}

TEST(Rpe, RotationDriftGivesKnownAngle) {
  // The estimate turns 0.25 degrees more than the ground truth per step: 2 degrees per metre.
  const auto gt = line_trajectory(80);
  std::vector<SE3> est;
  const double per_step = 0.25 * M_PI / 180.0;
  for (int i = 0; i < 80; ++i) est.push_back(gt[i] * SE3(so3_exp(Eigen::Vector3d(0, 0, per_step * i)), Eigen::Vector3d::Zero()));
  const auto r = compute_rpe(est, gt, {1.0});
  EXPECT_NEAR(r[0].rotation_deg.rmse, 2.0, 1e-9);
  EXPECT_NEAR(r[0].rotation_deg.max, 2.0, 1e-9);
  EXPECT_NEAR(r[0].rotation_deg.median, 2.0, 1e-9);
}

TEST(Rpe, SegmentsFollowTravelledDistanceNotIndex) {
  // Uneven spacing: steps of 0.5 m then 0.125 m; a 1 m segment from index 0 ends at index 2.
  std::vector<SE3> gt;
  double x = 0.0;
  for (int i = 0; i < 20; ++i) {
    gt.emplace_back(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, 0, 0));
    x += i < 4 ? 0.5 : 0.125;
  }
  auto est = gt;
  est[2].translation().y() = 0.3;  // only segments ending or starting at index 2 see this
  const auto r = compute_rpe(est, gt, {1.0});
  EXPECT_NEAR(r[0].translation_m.max, 0.3, 1e-12);
  EXPECT_NEAR(path_length(gt), 4 * 0.5 + 15 * 0.125, 1e-12);
}

TEST(Rpe, TooLongSegmentGivesNoSamples) {
  const auto gt = line_trajectory(10);  // 1.125 m long
  const auto r = compute_rpe(gt, gt, {5.0});
  EXPECT_EQ(r[0].translation_m.count, 0u);
}

TEST(Rpe, RejectsBadArguments) {
  const auto gt = line_trajectory(10);
  EXPECT_THROW(compute_rpe(gt, gt, {0.0}), Error);
  EXPECT_THROW(compute_rpe(gt, gt, {-1.0}), Error);
  EXPECT_THROW(compute_rpe(gt, gt, {NAN}), Error);
  EXPECT_THROW(compute_rpe(gt, gt, {1.0}, 0.0), Error);
  EXPECT_THROW(compute_rpe(gt, line_trajectory(9), {1.0}), Error);
}

}  // namespace
}  // namespace geoflow
