#include "eval/ate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

std::vector<SE3> curve_trajectory(int n) {
  std::vector<SE3> out;
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i;
    out.emplace_back(so3_exp(Eigen::Vector3d(0.2 * std::sin(0.4 * t), 0.1 * std::cos(0.3 * t), 0.5 * t)),
                     Eigen::Vector3d(3.0 * std::cos(0.5 * t), 2.0 * std::sin(0.7 * t), 0.5 * std::sin(0.3 * t)));
  }
  return out;
}

Sim3Transform known_sim3(double scale) {
  Sim3Transform S;
  S.T_target_source = SE3(so3_exp(Eigen::Vector3d(0.3, -0.2, 1.4)), Eigen::Vector3d(5.0, -3.0, 1.0));
  S.scale = scale;
  return S;
}

// The estimate that S maps onto gt: p_est = S^-1(p_gt + noise), R_est = R_S^T R_gt.
std::vector<SE3> estimate_from(const std::vector<SE3>& gt, const Sim3Transform& S, const std::vector<Eigen::Vector3d>& noise) {
  std::vector<SE3> est;
  const Eigen::Matrix3d R = S.T_target_source.rotation();
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const Eigen::Vector3d p = R.transpose() * (gt[i].translation() + noise[i] - S.T_target_source.translation()) / S.scale;
    est.emplace_back(Eigen::Matrix3d(R.transpose() * gt[i].rotation()), p);
  }
  return est;
}

TEST(ErrorStatistics, KnownAnswers) {
  const ErrorStatistics s = compute_error_statistics({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(compute_error_statistics({5.0, 1.0, 2.0}).median, 2.0);
  const ErrorStatistics e = compute_error_statistics({});
  EXPECT_EQ(e.count, 0u);
  EXPECT_EQ(e.rmse, 0.0);
}

TEST(Ate, PureSe3OffsetGivesZeroAfterSe3Alignment) {
  const auto gt = curve_trajectory(400);
  const auto est = estimate_from(gt, known_sim3(1.0), std::vector<Eigen::Vector3d>(gt.size(), Eigen::Vector3d::Zero()));
  const AteResult se3 = compute_ate(est, gt, AlignmentMode::kSE3);
  EXPECT_LT(se3.translation_m.rmse, 1e-12);
  EXPECT_LT(se3.translation_m.max, 1e-12);
  EXPECT_LT(se3.rotation_deg.max, 1e-9);
  EXPECT_DOUBLE_EQ(se3.S_gt_est.scale, 1.0);
  EXPECT_LT((se3.S_gt_est.T_target_source.matrix() - known_sim3(1.0).T_target_source.matrix()).norm(), 1e-10);
  // Without alignment the error is the offset itself.
  const AteResult none = compute_ate(est, gt, AlignmentMode::kNone);
  EXPECT_GT(none.translation_m.rmse, 1.0);
  EXPECT_NEAR(none.rotation_deg.mean, so3_log(known_sim3(1.0).T_target_source.quaternion()).norm() * 180.0 / M_PI, 1e-9);
}

TEST(Ate, ScaledEstimateGivesSim3Scale) {
  const auto gt = curve_trajectory(400);
  const auto est = estimate_from(gt, known_sim3(1.3), std::vector<Eigen::Vector3d>(gt.size(), Eigen::Vector3d::Zero()));
  const AteResult sim3 = compute_ate(est, gt, AlignmentMode::kSim3);
  EXPECT_NEAR(sim3.S_gt_est.scale, 1.3, 1e-12);
  EXPECT_LT(sim3.translation_m.rmse, 1e-12);
  const AteResult se3 = compute_ate(est, gt, AlignmentMode::kSE3);
  EXPECT_GT(se3.translation_m.rmse, 0.1);  // SE3 cannot absorb a 30% scale error
}

TEST(Ate, Sim3PlusGaussianNoiseGivesBackTheNoiseRmse) {
  const auto gt = curve_trajectory(2000);
  std::mt19937_64 rng(42);
  const double sigma = 0.02;
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<Eigen::Vector3d> noise;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    noise.emplace_back(g(rng), g(rng), g(rng));
    sum_sq += noise.back().squaredNorm();
  }
  const double noise_rmse = std::sqrt(sum_sq / gt.size());
  EXPECT_NEAR(noise_rmse, sigma * std::sqrt(3.0), 0.05 * sigma);  // the draw itself is sane
  const auto est = estimate_from(gt, known_sim3(1.3), noise);
  const AteResult sim3 = compute_ate(est, gt, AlignmentMode::kSim3);
  EXPECT_NEAR(sim3.translation_m.rmse, noise_rmse, 0.01 * noise_rmse);
  EXPECT_NEAR(sim3.S_gt_est.scale, 1.3, 2e-3);
  // Mean of |n| for 3-D Gaussian noise: sigma * 2 sqrt(2/pi).
  EXPECT_NEAR(sim3.translation_m.mean, sigma * 2.0 * std::sqrt(2.0 / M_PI), 0.05 * sigma);
  EXPECT_GT(sim3.translation_m.max, sim3.translation_m.rmse);
  EXPECT_LT(sim3.translation_m.median, sim3.translation_m.rmse);

  const auto est_se3 = estimate_from(gt, known_sim3(1.0), noise);
  const AteResult se3 = compute_ate(est_se3, gt, AlignmentMode::kSE3);
  EXPECT_NEAR(se3.translation_m.rmse, noise_rmse, 0.01 * noise_rmse);
}

TEST(Ate, RejectsDegenerateInput) {
  const auto gt = curve_trajectory(10);
  EXPECT_THROW(compute_ate({gt[0], gt[1]}, {gt[0], gt[1]}, AlignmentMode::kSE3), Error);
  EXPECT_THROW(compute_ate(gt, {gt[0]}, AlignmentMode::kNone), Error);
  std::vector<SE3> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i, 0, 0));
  EXPECT_THROW(compute_ate(line, line, AlignmentMode::kSim3), Error);
  // Unaligned ATE is defined for any input, even a straight line.
  EXPECT_EQ(compute_ate(line, line, AlignmentMode::kNone).translation_m.rmse, 0.0);
}

TEST(Ate, AlignmentModeNames) {
  EXPECT_EQ(parse_alignment_mode("se3"), AlignmentMode::kSE3);
  EXPECT_EQ(parse_alignment_mode("Sim3"), AlignmentMode::kSim3);
  EXPECT_EQ(parse_alignment_mode("NONE"), AlignmentMode::kNone);
  EXPECT_THROW(parse_alignment_mode("affine"), Error);
  EXPECT_STREQ(to_string(AlignmentMode::kSim3), "sim3");
}

}  // namespace
}  // namespace geoflow
