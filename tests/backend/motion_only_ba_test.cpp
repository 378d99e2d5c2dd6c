// Motion-only BA on the simulated 3-fisheye rig: a perturbed pose is recovered against fixed
// points, with outliers flagged; with the IMU to a fixed previous keyframe, and chained with a
// prior on the previous frame (the marginal information the previous call returned).
#include "backend/motion_only_ba.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "backend/ba_scenario.h"
#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

MotionOnlyBaProblem frame_problem(const test::BaScenario& sc, int k, std::mt19937_64& rng) {
  MotionOnlyBaProblem p;
  p.rig = sc.problem.rig;
  p.frame = sc.truth[k];
  p.frame.T_w_b =
      SE3(p.frame.T_w_b.rotation() * so3_exp(5.0 * M_PI / 180.0 * test::random_unit(rng)),
          p.frame.T_w_b.translation() + 0.10 * test::random_unit(rng));
  p.frame.v_w += 0.1 * test::random_unit(rng);
  p.frame.bias = ImuBias();
  for (const BaObservation& ob : sc.problem.observations) {
    if (ob.keyframe != k) continue;
    MotionOnlyObservation m;
    m.camera = ob.camera;
    m.P_w = sc.true_points[ob.point];
    m.uv = ob.uv;
    m.octave = ob.octave;
    m.depth = ob.depth;
    p.observations.push_back(m);
  }
  return p;
}

std::vector<bool> frame_outliers(const test::BaScenario& sc, int k) {
  std::vector<bool> flags;
  for (std::size_t i = 0; i < sc.problem.observations.size(); ++i) {
    if (sc.problem.observations[i].keyframe == k) flags.push_back(sc.true_outlier[i]);
  }
  return flags;
}

double position_error(const BaKeyframe& a, const BaKeyframe& b) {
  return (a.T_w_b.translation() - b.T_w_b.translation()).norm();
}
double rotation_error_deg(const BaKeyframe& a, const BaKeyframe& b) {
  return so3_log(Eigen::Matrix3d(a.T_w_b.rotation().transpose() * b.T_w_b.rotation())).norm() *
         180.0 / M_PI;
}

BaOptions motion_options() {
  BaOptions o;
  o.rounds = 4;  // ORB-SLAM3's tracking: 4 rounds of 10 iterations
  o.max_iterations = 10;
  return o;
}

TEST(MotionOnlyBundleAdjustment, RecoversPerturbedPoseAndFlagsOutliers) {
  test::BaScenarioOptions so;
  so.seed = 3;
  so.outlier_fraction = 0.1;
  so.with_imu = false;
  const test::BaScenario sc = test::make_ba_scenario(so);
  std::mt19937_64 rng(30);
  int tp = 0, fp = 0, fn = 0;  // over several frames: one frame has only ~60 outliers
  for (int k : {2, 4, 6, 8, 10}) {
    MotionOnlyBaProblem p = frame_problem(sc, k, rng);
    const MotionOnlyBaReport r = motion_only_bundle_adjustment(&p, motion_options());
    EXPECT_LT(position_error(p.frame, sc.truth[k]), 0.01);
    EXPECT_LT(rotation_error_deg(p.frame, sc.truth[k]), 0.2);
    const std::vector<bool> truth = frame_outliers(sc, k);
    for (std::size_t i = 0; i < truth.size(); ++i) {
      tp += r.outlier[i] && truth[i];
      fp += r.outlier[i] && !truth[i];
      fn += !r.outlier[i] && truth[i];
    }
    ASSERT_EQ(r.information.rows(), 6);
    EXPECT_GT(
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(r.information).eigenvalues().minCoeff(),
        0.0);
  }
  const double precision = double(tp) / std::max(1, tp + fp);
  const double recall = double(tp) / std::max(1, tp + fn);
  std::printf("motion-only outlier flags: precision %.3f recall %.3f (tp %d fp %d fn %d)\n",
              precision, recall, tp, fp, fn);
  EXPECT_GT(precision, 0.9);
  EXPECT_GT(recall, 0.9);
}

TEST(MotionOnlyBundleAdjustment, WithImuToFixedPreviousKeyframeRecoversVelocity) {
  test::BaScenarioOptions so;
  so.seed = 4;
  so.num_fixed_keyframes = 12;  // the scenario's problem keeps ground truth; edges at GT bias
  so.imu_edges_to_fixed = true;
  const test::BaScenario sc = test::make_ba_scenario(so);
  std::mt19937_64 rng(40);
  const int k = 6;
  MotionOnlyBaProblem p = frame_problem(sc, k, rng);
  p.previous = sc.truth[k - 1];
  p.imu = sc.problem.imu_edges[k - 1].preintegration;
  ASSERT_EQ(sc.problem.imu_edges[k - 1].to, k);
  const MotionOnlyBaReport r = motion_only_bundle_adjustment(&p, motion_options());
  EXPECT_LT(position_error(p.frame, sc.truth[k]), 0.01);
  EXPECT_LT(rotation_error_deg(p.frame, sc.truth[k]), 0.2);
  EXPECT_LT((p.frame.v_w - sc.truth[k].v_w).norm(), 0.02);
  // The bias random walk ties the new bias to the previous keyframe's (true) bias.
  EXPECT_LT((p.frame.bias.b_g - sc.truth[k].bias.b_g).norm(), 2e-3);
  ASSERT_EQ(r.information.rows(), 15);
}

TEST(MotionOnlyBundleAdjustment, ChainsWithPriorOnPreviousFrame) {
  test::BaScenarioOptions so;
  so.seed = 5;
  so.num_fixed_keyframes = 12;
  so.imu_edges_to_fixed = true;
  const test::BaScenario sc = test::make_ba_scenario(so);
  std::mt19937_64 rng(50);
  // Frame 5 against the fixed keyframe 4, then frame 6 against frame 5 (free, with prior).
  MotionOnlyBaProblem p5 = frame_problem(sc, 5, rng);
  p5.previous = sc.truth[4];
  p5.imu = sc.problem.imu_edges[4].preintegration;
  const MotionOnlyBaReport r5 = motion_only_bundle_adjustment(&p5, motion_options());
  ASSERT_EQ(r5.information.rows(), 15);
  const Eigen::Matrix<double, 15, 15> info = r5.information;
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(info).eigenvalues().minCoeff(), 0.0);

  MotionOnlyBaProblem p6 = frame_problem(sc, 6, rng);
  p6.previous = p5.frame;
  p6.imu = sc.problem.imu_edges[5].preintegration;
  p6.previous_prior_information = info;
  const BaKeyframe prev_before = *p6.previous;
  motion_only_bundle_adjustment(&p6, motion_options());
  EXPECT_LT(position_error(p6.frame, sc.truth[6]), 0.01);
  EXPECT_LT(rotation_error_deg(p6.frame, sc.truth[6]), 0.2);
  EXPECT_LT((p6.frame.v_w - sc.truth[6].v_w).norm(), 0.02);
  // The previous frame moved at most within its (tight) prior.
  EXPECT_LT(position_error(*p6.previous, prev_before), 0.005);
  EXPECT_LT(position_error(*p6.previous, sc.truth[5]), 0.01);
}

TEST(MotionOnlyBundleAdjustment, RejectsInconsistentInput) {
  test::BaScenarioOptions so;
  so.with_imu = false;
  const test::BaScenario sc = test::make_ba_scenario(so);
  std::mt19937_64 rng(60);
  MotionOnlyBaProblem p = frame_problem(sc, 3, rng);
  p.previous = sc.truth[2];  // previous without imu
  EXPECT_THROW(motion_only_bundle_adjustment(&p), Error);
  p.previous.reset();
  p.observations[0].camera = 7;
  EXPECT_THROW(motion_only_bundle_adjustment(&p), Error);
  p.observations[0].camera = 0;
  p.rig = nullptr;
  EXPECT_THROW(motion_only_bundle_adjustment(&p), Error);
}

}  // namespace
}  // namespace geoflow
