#include "eval/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

constexpr int64_t kMs = 1000000;

// Ground truth at 200 Hz along a 3-D curve, 40 s.
Trajectory make_ground_truth() {
  Trajectory gt;
  for (int i = 0; i < 8000; ++i) {
    const double t = 0.005 * i;
    gt.push_back({1'000'000'000'000LL + i * 5 * kMs,
                  SE3(so3_exp(Eigen::Vector3d(0.1 * std::sin(t), 0.1 * std::cos(0.5 * t), 0.3 * t)),
                      Eigen::Vector3d(3.0 * std::cos(0.3 * t), 2.0 * std::sin(0.4 * t), 0.4 * std::sin(0.2 * t)))});
  }
  return gt;
}

// 20 Hz estimate, 2 ms after the ground-truth stamps, moved by a Sim(3) and noise.
Trajectory make_estimate(const Trajectory& gt, double scale, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  const SE3 T(so3_exp(Eigen::Vector3d(0.5, 0.1, -2.0)), Eigen::Vector3d(-4.0, 2.0, 0.5));
  const Eigen::Matrix3d R = T.rotation();
  Trajectory est;
  for (std::size_t i = 0; i < gt.size(); i += 10) {
    const Eigen::Vector3d n(g(rng), g(rng), g(rng));
    const Eigen::Vector3d p = R.transpose() * (gt[i].T_w_b.translation() + n - T.translation()) / scale;
    est.push_back({gt[i].t_ns + 2 * kMs, SE3(Eigen::Matrix3d(R.transpose() * gt[i].T_w_b.rotation()), p)});
  }
  return est;
}

TEST(Evaluation, KnownSim3AndNoise) {
  const Trajectory gt = make_ground_truth();
  const Trajectory est = make_estimate(gt, 1.3, 0.01, 5);
  EvaluationOptions opt;
  opt.alignment = AlignmentMode::kSim3;
  const EvaluationReport r = evaluate_trajectory(est, gt, opt);
  EXPECT_EQ(r.matched_count, est.size());
  EXPECT_DOUBLE_EQ(r.matched_fraction, 1.0);
  EXPECT_NEAR(r.gt_matched_fraction, 0.1, 1e-12);
  EXPECT_NEAR(r.ate_sim3.S_gt_est.scale, 1.3, 5e-3);
  EXPECT_NEAR(r.ate_sim3.translation_m.rmse, 0.01 * std::sqrt(3.0), 0.1 * 0.01 * std::sqrt(3.0));
  EXPECT_GT(r.ate_se3.translation_m.rmse, 0.2);
  EXPECT_FALSE(r.ate_none.has_value());
  EXPECT_DOUBLE_EQ(r.rpe_scale, r.ate_sim3.S_gt_est.scale);
  ASSERT_EQ(r.rpe.size(), 4u);
  for (const auto& s : r.rpe) {
    EXPECT_GT(s.translation_m.count, 0u);
    // Scale-corrected relative error ~ noise of two poses, far below a 30% scale error.
    EXPECT_LT(s.translation_m.rmse, 0.06);
  }
}

TEST(Evaluation, PartialOverlapGivesMatchedFraction) {
  const Trajectory gt = make_ground_truth();
  Trajectory est = make_estimate(gt, 1.0, 0.0, 6);
  // Shift the second half of the estimate beyond the ground truth's end.
  const std::size_t half = est.size() / 2;
  Trajectory shifted(est.begin(), est.begin() + static_cast<std::ptrdiff_t>(half));
  for (std::size_t i = half; i < est.size(); ++i) shifted.push_back({est[i].t_ns + 100'000 * kMs, est[i].T_w_b});
  const EvaluationReport r = evaluate_trajectory(shifted, gt);
  EXPECT_EQ(r.matched_count, half);
  EXPECT_NEAR(r.matched_fraction, 0.5, 1e-12);
  EXPECT_LT(r.ate_se3.translation_m.rmse, 1e-9);
}

TEST(Evaluation, MaxDtControlsMatching) {
  const Trajectory gt = make_ground_truth();
  const Trajectory est = make_estimate(gt, 1.0, 0.0, 7);  // 2 ms after ground truth
  EvaluationOptions opt;
  opt.max_dt_ns = 1 * kMs;
  // 2 ms offsets and 5 ms ground-truth spacing: the nearest ground truth is 2 or 3 ms away.
  try {
    evaluate_trajectory(est, gt, opt);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("only 0 of"), std::string::npos) << e.what();
  }
  opt.max_dt_ns = 2 * kMs;
  EXPECT_EQ(evaluate_trajectory(est, gt, opt).matched_count, est.size());
}

TEST(Evaluation, NoneAlignmentIsReportedOnlyWhenAsked) {
  const Trajectory gt = make_ground_truth();
  Trajectory est;
  for (std::size_t i = 0; i < gt.size(); i += 20) est.push_back(gt[i]);
  EvaluationOptions opt;
  opt.alignment = AlignmentMode::kNone;
  const EvaluationReport r = evaluate_trajectory(est, gt, opt);
  ASSERT_TRUE(r.ate_none.has_value());
  EXPECT_LT(r.ate_none->translation_m.rmse, 1e-12);
  const nlohmann::json j = to_json(r);
  EXPECT_TRUE(j["ate"].contains("none"));
  EXPECT_EQ(j["alignment"], "none");
  EXPECT_FALSE(to_json(evaluate_trajectory(est, gt))["ate"].contains("none"));
  EXPECT_NE(format_report(r).find("ATE none:"), std::string::npos);
}

TEST(Evaluation, JsonHasTheDocumentedKeysAndSameNumbers) {
  const Trajectory gt = make_ground_truth();
  const Trajectory est = make_estimate(gt, 1.1, 0.02, 8);
  EvaluationOptions opt;
  opt.rpe_lengths_m = {1.0, 500.0};
  const EvaluationReport r = evaluate_trajectory(est, gt, opt);
  const nlohmann::json j = nlohmann::json::parse(to_json(r).dump());  // survives serialisation
  for (const char* a : {"se3", "sim3"}) {
    for (const char* k : {"rmse", "mean", "median", "max", "scale", "rot_rmse_deg", "rot_mean_deg", "rot_median_deg",
                          "rot_max_deg"}) {
      EXPECT_TRUE(j["ate"][a][k].is_number()) << a << "." << k;
    }
  }
  EXPECT_DOUBLE_EQ(j["ate"]["se3"]["rmse"].get<double>(), r.ate_se3.translation_m.rmse);
  EXPECT_DOUBLE_EQ(j["ate"]["sim3"]["scale"].get<double>(), r.ate_sim3.S_gt_est.scale);
  EXPECT_DOUBLE_EQ(j["ate"]["se3"]["scale"].get<double>(), 1.0);
  EXPECT_EQ(j["matched"]["count"].get<std::size_t>(), r.matched_count);
  EXPECT_DOUBLE_EQ(j["matched"]["fraction"].get<double>(), r.matched_fraction);
  EXPECT_EQ(j["matched"]["est_count"].get<std::size_t>(), est.size());
  EXPECT_EQ(j["matched"]["gt_count"].get<std::size_t>(), gt.size());
  EXPECT_DOUBLE_EQ(j["max_dt_s"].get<double>(), 0.01);
  ASSERT_TRUE(j["rpe"].is_array());
  ASSERT_EQ(j["rpe"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["rpe"][0]["length_m"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["rpe"][0]["trans_rmse_m"].get<double>(), r.rpe[0].translation_m.rmse);
  EXPECT_DOUBLE_EQ(j["rpe"][0]["rot_rmse_deg"].get<double>(), r.rpe[0].rotation_deg.rmse);
  EXPECT_EQ(j["rpe"][1]["count"].get<int>(), 0);  // longer than the trajectory
  EXPECT_TRUE(j["rpe"][1]["trans_rmse_m"].is_null());

  const std::string text = format_report(r);
  EXPECT_NE(text.find("ATE 6-DoF (SE3):"), std::string::npos);
  EXPECT_NE(text.find("ATE 7-DoF (Sim3):"), std::string::npos);
  EXPECT_NE(text.find("RPE 1 m:"), std::string::npos);
  EXPECT_NE(text.find("RPE 500 m: no segments"), std::string::npos);
  char expected[64];
  std::snprintf(expected, sizeof(expected), "rmse %.6f m", r.ate_se3.translation_m.rmse);
  EXPECT_NE(text.find(expected), std::string::npos) << text;
  std::snprintf(expected, sizeof(expected), "scale %.6f", r.ate_sim3.S_gt_est.scale);
  EXPECT_NE(text.find(expected), std::string::npos) << text;
}

TEST(Evaluation, KittiMetricOnlyWhenAskedWithTheSameNumbersInJsonAndText) {
  const Trajectory gt = make_ground_truth();
  const Trajectory est = make_estimate(gt, 1.0, 0.0, 9);
  EXPECT_FALSE(evaluate_trajectory(est, gt).kitti.has_value());
  EXPECT_FALSE(to_json(evaluate_trajectory(est, gt)).contains("kitti"));
  EvaluationOptions opt;
  opt.kitti_metric = true;
  const EvaluationReport r = evaluate_trajectory(est, gt, opt);
  ASSERT_TRUE(r.kitti.has_value());
  // A rigidly moved noise-free estimate: no relative error. The 33 m curve takes the short-path lengths.
  EXPECT_FALSE(r.kitti->devkit_lengths);
  EXPECT_EQ(r.kitti->lengths_m.size(), 8u);
  ASSERT_GT(r.kitti->count, 0u);
  EXPECT_LT(r.kitti->translation_percent, 1e-6);
  EXPECT_LT(r.kitti->rotation_deg_per_100m, 1e-6);
  const nlohmann::json j = nlohmann::json::parse(to_json(r).dump());
  EXPECT_EQ(j["kitti"]["lengths_m"].get<std::vector<double>>(), r.kitti->lengths_m);
  EXPECT_EQ(j["kitti"]["devkit_lengths"], false);
  EXPECT_EQ(j["kitti"]["step"], 10);
  EXPECT_EQ(j["kitti"]["count"].get<std::size_t>(), r.kitti->count);
  EXPECT_DOUBLE_EQ(j["kitti"]["trans_err_percent"].get<double>(), r.kitti->translation_percent);
  EXPECT_DOUBLE_EQ(j["kitti"]["rot_err_deg_per_100m"].get<double>(), r.kitti->rotation_deg_per_100m);
  ASSERT_EQ(j["kitti"]["per_length"].size(), 8u);
  EXPECT_EQ(j["kitti"]["per_length"][0]["count"].get<std::size_t>(), r.kitti->per_length[0].count);
  const std::string text = format_report(r);
  EXPECT_NE(text.find("KITTI metric: lengths "), std::string::npos) << text;
  EXPECT_NE(text.find("path shorter than 100 m"), std::string::npos) << text;
  EXPECT_NE(text.find("sub-sequences)"), std::string::npos) << text;

  // Lengths longer than the path: the keys stay, the figures are null.
  opt.kitti_lengths_m = {1000.0};
  const nlohmann::json none = to_json(evaluate_trajectory(est, gt, opt));
  EXPECT_EQ(none["kitti"]["count"], 0);
  EXPECT_TRUE(none["kitti"]["trans_err_percent"].is_null());
  EXPECT_TRUE(none["kitti"]["per_length"][0]["rot_err_deg_per_100m"].is_null());
  EXPECT_NE(format_report(evaluate_trajectory(est, gt, opt)).find("KITTI metric: no sub-sequences"), std::string::npos);
}

TEST(Evaluation, TooFewMatchesExplainsTimeRanges) {
  const Trajectory gt = make_ground_truth();
  Trajectory est = make_estimate(gt, 1.0, 0.0, 9);
  for (auto& p : est) p.t_ns /= 1000;  // microseconds by mistake
  try {
    evaluate_trajectory(est, gt);
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("only 0 of 800"), std::string::npos) << msg;
    EXPECT_NE(msg.find("ground truth"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace geoflow
