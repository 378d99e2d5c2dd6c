// Local visual-inertial BA on the simulated 3-fisheye rig: convergence to ground truth from
// perturbed poses and zero biases, bias recovery, and outlier flags with 10 % wrong matches.
#include <gtest/gtest.h>

#include "backend/ba_scenario.h"
#include "backend/bundle_adjustment.h"

namespace geoflow {
namespace {

BaOptions test_options() {
  BaOptions o;
  o.max_iterations = 20;
  o.max_solver_time_s = 5.0;
  return o;
}

TEST(LocalBundleAdjustment, ScenarioHasRealisticCounts) {
  test::BaScenarioOptions so;
  const test::BaScenario sc = test::make_ba_scenario(so);
  // ~100-200 observations per camera and keyframe.
  const double per_camera = double(sc.problem.observations.size()) / (so.num_keyframes * 3);
  EXPECT_GT(per_camera, 80.0);
  EXPECT_LT(per_camera, 250.0);
  EXPECT_EQ(sc.problem.imu_edges.size(), 9u);
  const test::PoseErrors e0 = test::pose_errors(sc.problem.keyframes, sc.truth, 3);
  EXPECT_NEAR(e0.position_rmse_m, 0.10, 1e-9);
  EXPECT_NEAR(e0.rotation_rmse_deg, 5.0, 1e-6);
}

TEST(LocalBundleAdjustment, VisualInertialConvergesAndRecoversBiases) {
  test::BaScenarioOptions so;
  test::BaScenario sc = test::make_ba_scenario(so);
  const BaReport r = local_bundle_adjustment(&sc.problem, 10, test_options());
  EXPECT_EQ(r.num_free_keyframes, 10);
  EXPECT_EQ(r.num_fixed_keyframes, 3);
  const test::PoseErrors e = test::pose_errors(sc.problem.keyframes, sc.truth, 3);
  EXPECT_LT(e.position_rmse_m, 0.01) << r.message;
  EXPECT_LT(e.rotation_rmse_deg, 0.2) << r.message;
  double bg_err = 0.0, ba_err = 0.0, bg_true = 0.0, ba_true = 0.0, v_err = 0.0;
  for (int k = 3; k < 13; ++k) {
    bg_err = std::max(bg_err, (sc.problem.keyframes[k].bias.b_g - sc.truth[k].bias.b_g).norm());
    ba_err = std::max(ba_err, (sc.problem.keyframes[k].bias.b_a - sc.truth[k].bias.b_a).norm());
    v_err = std::max(v_err, (sc.problem.keyframes[k].v_w - sc.truth[k].v_w).norm());
    bg_true = std::max(bg_true, sc.truth[k].bias.b_g.norm());
    ba_true = std::max(ba_true, sc.truth[k].bias.b_a.norm());
  }
  std::printf(
      "pos %.4f m rot %.4f deg  |bg err| %.5f of %.5f  |ba err| %.4f of %.4f  v %.4f  "
      "iters %d time %.3f s\n",
      e.position_rmse_m, e.rotation_rmse_deg, bg_err, bg_true, ba_err, ba_true, v_err, r.iterations,
      r.solve_time_s);
  EXPECT_LT(bg_err, 0.2 * bg_true);
  EXPECT_LT(ba_err, 0.5 * ba_true);
  EXPECT_LT(v_err, 0.02);
}

TEST(LocalBundleAdjustment, FlagsTenPercentOutliers) {
  test::BaScenarioOptions so;
  so.seed = 2;
  so.outlier_fraction = 0.10;
  test::BaScenario sc = test::make_ba_scenario(so);
  const BaReport r = local_bundle_adjustment(&sc.problem, 10, test_options());
  const test::PoseErrors e = test::pose_errors(sc.problem.keyframes, sc.truth, 3);
  EXPECT_LT(e.position_rmse_m, 0.01);
  EXPECT_LT(e.rotation_rmse_deg, 0.2);
  int tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < sc.true_outlier.size(); ++i) {
    if (!r.used[i]) continue;
    tp += r.outlier[i] && sc.true_outlier[i];
    fp += r.outlier[i] && !sc.true_outlier[i];
    fn += !r.outlier[i] && sc.true_outlier[i];
  }
  const double precision = double(tp) / std::max(1, tp + fp);
  const double recall = double(tp) / std::max(1, tp + fn);
  std::printf("outliers: tp %d fp %d fn %d precision %.3f recall %.3f pos %.4f rot %.4f\n", tp, fp,
              fn, precision, recall, e.position_rmse_m, e.rotation_rmse_deg);
  EXPECT_GT(precision, 0.9);
  EXPECT_GT(recall, 0.9);
}

TEST(LocalBundleAdjustment, ImuEdgeToTheKeyframeBeforeTheWindowPullsItInFixed) {
  // ORB-SLAM3's local inertial BA: the keyframe before the window enters, fixed, through its
  // IMU edge (here with its ground-truth state, as an earlier BA would have left it).
  test::BaScenarioOptions so;
  so.seed = 9;
  so.imu_edges_to_fixed = true;
  test::BaScenario sc = test::make_ba_scenario(so);
  // Keep only the observations of the window (keyframes 3..12) so that the fixed keyframes
  // 0..2 are not covisible; keyframe 2 must still come in through the IMU edge 2 -> 3.
  std::vector<BaObservation> kept;
  for (const BaObservation& ob : sc.problem.observations) {
    if (ob.keyframe >= 3) kept.push_back(ob);
  }
  sc.problem.observations = kept;
  const BaReport r = local_bundle_adjustment(&sc.problem, 10, test_options());
  EXPECT_EQ(r.num_free_keyframes, 10);
  EXPECT_EQ(r.num_fixed_keyframes, 1);
  EXPECT_EQ(r.gauge_keyframe, -1);
  const test::PoseErrors e = test::pose_errors(sc.problem.keyframes, sc.truth, 3);
  std::printf("window tied by IMU only: pos %.4f m rot %.4f deg\n", e.position_rmse_m,
              e.rotation_rmse_deg);
  EXPECT_LT(e.rotation_rmse_deg, 0.2);
  EXPECT_LT(e.position_rmse_m, 0.03);
  // The fixed keyframe did not move.
  EXPECT_LT((sc.problem.keyframes[2].T_w_b.translation() - sc.truth[2].T_w_b.translation()).norm(),
            1e-12);
}

}  // namespace
}  // namespace geoflow
