// Global BA over all keyframes and points of the simulated scenario (visual and visual-
// inertial, with RGB-D depth on one camera), relative-pose (GICP) edges, and input checks.
#include <gtest/gtest.h>

#include <algorithm>

#include "backend/ba_scenario.h"
#include "backend/bundle_adjustment.h"
#include "common/error.h"

namespace geoflow {
namespace {

BaOptions global_options() {
  BaOptions o;
  o.max_iterations = 30;
  o.max_solver_time_s = 10.0;
  return o;
}

// Median point error (a few points seen from one direction only stay poorly constrained).
double point_median_error(const test::BaScenario& sc) {
  std::vector<double> e;
  for (std::size_t i = 0; i < sc.true_points.size(); ++i) {
    e.push_back((sc.problem.points[i].P_w - sc.true_points[i]).norm());
  }
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

// With one fixed keyframe the map's scale rests on the 8 cm camera baselines and the IMU, and
// with gentle handheld rotations the accelerometer bias absorbs much of a scale error, so the
// noise-limited optimum is ~1 % off in scale (shrinking with the pixel noise). The test checks
// that global BA from perturbed values reaches the same optimum as from the ground truth.
TEST(GlobalBundleAdjustment, VisualInertialReachesTheNoiseLimitedOptimum) {
  test::BaScenarioOptions so;
  so.seed = 6;
  so.num_keyframes = 16;
  so.num_fixed_keyframes = 1;
  so.outlier_fraction = 0.05;
  test::BaScenario sc = test::make_ba_scenario(so);
  // The same problem started at the ground truth (poses, velocities, biases and points).
  BaProblem oracle = sc.problem;
  for (std::size_t k = 0; k < oracle.keyframes.size(); ++k) {
    const bool fixed = oracle.keyframes[k].fixed;
    oracle.keyframes[k] = sc.truth[k];
    oracle.keyframes[k].fixed = fixed;
  }
  for (std::size_t i = 0; i < oracle.points.size(); ++i) oracle.points[i].P_w = sc.true_points[i];
  global_bundle_adjustment(&oracle, global_options());

  const test::PoseErrors e0 = test::pose_errors(sc.problem.keyframes, sc.truth, 1);
  const double p0 = point_median_error(sc);
  const BaReport r = global_bundle_adjustment(&sc.problem, global_options());
  const test::PoseErrors e = test::pose_errors(sc.problem.keyframes, sc.truth, 1);
  const test::PoseErrors to_oracle = test::pose_errors(sc.problem.keyframes, oracle.keyframes, 1);
  std::printf(
      "global VI-BA: pos %.4f -> %.4f m, rot %.3f -> %.4f deg, median point error %.4f -> "
      "%.4f m; from the ground-truth-started optimum: %.5f m, %.5f deg\n",
      e0.position_rmse_m, e.position_rmse_m, e0.rotation_rmse_deg, e.rotation_rmse_deg, p0,
      point_median_error(sc), to_oracle.position_rmse_m, to_oracle.rotation_rmse_deg);
  EXPECT_EQ(r.num_free_keyframes, 15);
  EXPECT_LT(e.position_rmse_m, 0.25 * e0.position_rmse_m);
  EXPECT_LT(e.rotation_rmse_deg, 0.2);
  EXPECT_LT(point_median_error(sc), 0.5 * p0);
  EXPECT_LT(to_oracle.position_rmse_m, 0.002);
  EXPECT_LT(to_oracle.rotation_rmse_deg, 0.02);
  EXPECT_LT(r.final_cost, r.initial_cost);
}

TEST(GlobalBundleAdjustment, VisualOnlyWithGaugeAndDepth) {
  test::BaScenarioOptions so;
  so.seed = 7;
  so.with_imu = false;
  so.num_fixed_keyframes = 0;  // nothing fixed: the first keyframe is fixed for the gauge
  so.depth_on_camera0 = true;
  test::BaScenario sc = test::make_ba_scenario(so);
  // Keyframe 0 keeps its perturbed pose as the gauge; compare relative to it.
  BaOptions o = global_options();
  o.depth_sigma_const = so.depth_sigma;
  o.depth_sigma_quadratic = 0.0;
  const SE3 gauge = sc.problem.keyframes[0].T_w_b;
  const BaReport r = global_bundle_adjustment(&sc.problem, o);
  EXPECT_EQ(r.gauge_keyframe, 0);
  const SE3 align = sc.truth[0].T_w_b * gauge.inverse();  // maps the estimate's world to truth
  double s = 0.0;
  for (std::size_t k = 1; k < sc.truth.size(); ++k) {
    s += ((align * sc.problem.keyframes[k].T_w_b).translation() - sc.truth[k].T_w_b.translation())
             .squaredNorm();
  }
  const double rmse = std::sqrt(s / (sc.truth.size() - 1));
  std::printf("global visual BA with depth: aligned position RMSE %.4f m\n", rmse);
  EXPECT_LT(rmse, 0.01);
  EXPECT_LT((sc.problem.keyframes[0].T_w_b.translation() - gauge.translation()).norm(), 1e-12);
}

TEST(GlobalBundleAdjustment, RelativePoseEdgeHoldsKeyframeWithoutObservations) {
  test::BaScenarioOptions so;
  so.seed = 8;
  so.with_imu = false;
  test::BaScenario sc = test::make_ba_scenario(so);
  const int k = 7;
  // Keyframe k loses its observations; a GICP edge from keyframe k-1 is all that holds it.
  std::vector<BaObservation> kept;
  for (const BaObservation& ob : sc.problem.observations) {
    if (ob.keyframe != k) kept.push_back(ob);
  }
  sc.problem.observations = kept;
  BaRelativePoseEdge e;
  e.from = k - 1;
  e.to = k;
  e.T_from_to = sc.truth[k - 1].T_w_b.inverse() * sc.truth[k].T_w_b;
  e.information = 1e4 * Matrix6d::Identity();
  sc.problem.relative_pose_edges.push_back(e);
  global_bundle_adjustment(&sc.problem, global_options());
  EXPECT_LT((sc.problem.keyframes[k].T_w_b.translation() - sc.truth[k].T_w_b.translation()).norm(),
            0.01);
}

TEST(BundleAdjustment, RejectsInvalidInput) {
  test::BaScenarioOptions so;
  so.num_keyframes = 4;
  so.with_imu = false;
  test::BaScenario sc = test::make_ba_scenario(so);
  BaProblem p = sc.problem;
  p.observations[0].point = 100000;
  EXPECT_THROW(global_bundle_adjustment(&p), Error);
  p = sc.problem;
  p.observations[0].camera = 3;
  EXPECT_THROW(global_bundle_adjustment(&p), Error);
  p = sc.problem;
  p.rig = nullptr;
  EXPECT_THROW(global_bundle_adjustment(&p), Error);
  p = sc.problem;
  EXPECT_THROW(local_bundle_adjustment(&p, std::vector<int>{0, 9}), Error);
  BaOptions o;
  o.rounds = 0;
  EXPECT_THROW(global_bundle_adjustment(&p, o), Error);
}

}  // namespace
}  // namespace geoflow
