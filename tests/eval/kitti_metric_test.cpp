// KITTI's odometry metric against known answers: zero for a perfect (or rigidly moved) estimate,
// |s - 1| * 100 % for a scale error, the drift rate for a yaw drift, the devkit's stepping.
#include "eval/kitti_metric.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

// Straight drive with 0.125 m steps (exact in binary): the devkit's "first pose further than L"
// is then exactly L + 0.125 m away, which the expected values below account for.
constexpr double kStep = 0.125;

std::vector<SE3> straight_drive(int n, double step = kStep) {
  // Positions along the world z axis stay exact; the orientation need not follow the path.
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.1, -0.4, 0.2));
  const Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  std::vector<SE3> out;
  for (int i = 0; i < n; ++i) out.emplace_back(R, direction * (step * i));
  return out;
}

TEST(KittiMetric, SegmentLengthsFollowTheDevkitOrTheShortPathRule) {
  bool devkit = false;
  EXPECT_EQ(kitti_segment_lengths(1000.0, &devkit), kitti_devkit_lengths_m());
  EXPECT_TRUE(devkit);
  EXPECT_EQ(kitti_segment_lengths(250.0, &devkit), (std::vector<double>{100.0, 200.0}));
  EXPECT_TRUE(devkit);
  // The piece of sequence 90 is ~45 m: 10%..80% of it, rounded to 1 m.
  EXPECT_EQ(kitti_segment_lengths(45.0, &devkit), (std::vector<double>{5, 9, 14, 18, 23, 27, 32, 36}));
  EXPECT_FALSE(devkit);
  EXPECT_EQ(kitti_segment_lengths(100.0, &devkit), (std::vector<double>{10, 20, 30, 40, 50, 60, 70, 80}));
  EXPECT_FALSE(devkit);
  EXPECT_EQ(kitti_segment_lengths(3.0), (std::vector<double>{1, 2}));
  EXPECT_TRUE(kitti_segment_lengths(1.0).empty());
}

TEST(KittiMetric, PerfectAndRigidlyMovedEstimatesGiveZero) {
  const std::vector<SE3> gt = straight_drive(7000);  // 875 m: all devkit lengths fit
  const KittiMetricResult same = compute_kitti_metric(gt, gt);
  EXPECT_EQ(same.lengths_m, kitti_devkit_lengths_m());
  EXPECT_TRUE(same.devkit_lengths);
  EXPECT_FALSE(same.lengths_given);
  ASSERT_GT(same.count, 0u);
  EXPECT_EQ(same.translation_percent, 0.0);
  EXPECT_EQ(same.rotation_deg_per_100m, 0.0);
  // The metric is relative: an estimate in another world frame has no error either.
  const SE3 A(so3_exp(Eigen::Vector3d(0.7, 0.2, -1.1)), Eigen::Vector3d(10, -4, 2));
  std::vector<SE3> moved;
  for (const SE3& T : gt) moved.push_back(A * T);
  const KittiMetricResult r = compute_kitti_metric(moved, gt);
  EXPECT_LT(r.translation_percent, 1e-9);
  EXPECT_LT(r.rotation_deg_per_100m, 1e-9);
}

TEST(KittiMetric, ScaleErrorGivesItsPercentage) {
  const std::vector<SE3> gt = straight_drive(7000);
  const double s = 1.03;
  const std::vector<SE3> est = straight_drive(7000, kStep * s);
  const KittiMetricResult r = compute_kitti_metric(est, gt);
  ASSERT_EQ(r.per_length.size(), 8u);
  for (const KittiLengthError& e : r.per_length) {
    ASSERT_GT(e.count, 0u);
    EXPECT_NEAR(e.translation_percent, 100.0 * (s - 1.0) * (e.length_m + kStep) / e.length_m, 1e-8) << e.length_m;
    EXPECT_NEAR(e.rotation_deg_per_100m, 0.0, 1e-9);
  }
  EXPECT_NEAR(r.translation_percent, 3.0, 3.0 * kStep / 100.0 + 1e-9);
  // Scaling the estimate back removes it (the Sim3 scale for monocular estimates).
  EXPECT_LT(compute_kitti_metric(est, gt, {}, 10, 1.0 / s).translation_percent, 1e-9);
}

TEST(KittiMetric, YawDriftGivesItsRate) {
  const std::vector<SE3> gt = straight_drive(7000);
  // 1.5 deg of yaw (about the body's y axis) per 100 m of travel.
  const double rate_rad_per_m = 1.5 / 100.0 * M_PI / 180.0;
  std::vector<SE3> est;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const double d = kStep * static_cast<double>(i);
    est.emplace_back(gt[i].rotation() * so3_exp(Eigen::Vector3d(0, rate_rad_per_m * d, 0)), gt[i].translation());
  }
  const KittiMetricResult r = compute_kitti_metric(est, gt);
  for (const KittiLengthError& e : r.per_length) {
    EXPECT_NEAR(e.rotation_deg_per_100m, 1.5 * (e.length_m + kStep) / e.length_m, 1e-7) << e.length_m;
  }
  EXPECT_NEAR(r.rotation_deg_per_100m, 1.5, 1.5 * kStep / 100.0 + 1e-7);
  EXPECT_GT(r.translation_percent, 0.0);  // the drifting heading also moves the end point
}

TEST(KittiMetric, FirstPosesEveryTenthAndShortPathLengths) {
  // 51 poses 1 m apart (50 m, like the 5 s KITTI piece): lengths 5, 10, ..., 40 m.
  const std::vector<SE3> gt = straight_drive(51, 1.0);
  const KittiMetricResult r = compute_kitti_metric(gt, gt);
  EXPECT_FALSE(r.devkit_lengths);
  EXPECT_EQ(r.lengths_m, (std::vector<double>{5, 10, 15, 20, 25, 30, 35, 40}));
  EXPECT_EQ(r.step, 10u);
  // First poses 0, 10, 20, 30, 40; the last pose must lie strictly further than L.
  const std::vector<std::size_t> expected = {5, 4, 4, 3, 3, 2, 2, 1};
  ASSERT_EQ(r.per_length.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(r.per_length[k].count, expected[k]) << r.lengths_m[k];
  EXPECT_EQ(r.count, 24u);
  // Step 1 starts everywhere.
  EXPECT_EQ(compute_kitti_metric(gt, gt, {40.0}, 1).count, 10u);
  // A length longer than the path: no sub-sequences, zeros, not NaN.
  const KittiMetricResult none = compute_kitti_metric(gt, gt, {60.0});
  EXPECT_TRUE(none.lengths_given);
  EXPECT_EQ(none.count, 0u);
  EXPECT_EQ(none.translation_percent, 0.0);
}

TEST(KittiMetric, RejectsBadArguments) {
  const std::vector<SE3> gt = straight_drive(20, 1.0);
  const std::vector<SE3> shorter(gt.begin(), gt.end() - 1);
  EXPECT_THROW(compute_kitti_metric(shorter, gt), Error);
  EXPECT_THROW(compute_kitti_metric(gt, gt, {}, 0), Error);
  EXPECT_THROW(compute_kitti_metric(gt, gt, {-5.0}), Error);
  EXPECT_THROW(compute_kitti_metric(gt, gt, {std::nan("")}), Error);
  EXPECT_THROW(compute_kitti_metric(gt, gt, {}, 10, 0.0), Error);
}

}  // namespace
}  // namespace geoflow
