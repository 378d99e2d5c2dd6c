// Sim(3) solver: a known similarity between two keyframes' points (30% outliers, pixel and
// 3-D noise, every camera of a mixed pinhole/fisheye rig and a single camera) is recovered
// tightly with the right inliers; too few or degenerate (collinear, coincident) correspondences
// are rejected cleanly, bad cameras and non-finite values are errors; a seed repeats a result.
#include "loop/sim3_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "backend/sim3_algebra.h"
#include "backend/test_rigs.h"
#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

struct Sim3Scenario {
  Sim3Transform truth;
  std::vector<Sim3Correspondence> correspondences;
  std::vector<bool> is_outlier;
};

// Keyframe 2 (the identity body) sees points in every camera of `rig`; keyframe 1 is at
// truth^-1 with its map `scale` times smaller (P_1 = truth^-1 P_2). A fraction of the pairs get
// the wrong P_2 (another point), every pixel 0.5 px noise and every point 1% noise in depth.
Sim3Scenario make_scenario(const Rig& rig, int per_camera, double outlier_fraction, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Sim3Scenario s;
  s.truth = {SE3(so3_exp(Eigen::Vector3d(0.02, -0.05, 0.12)), Eigen::Vector3d(0.25, -0.1, 0.05)), 1.35};
  const Sim3Transform inv = inverse(s.truth);
  std::vector<Eigen::Vector3d> others;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    int made = 0;
    while (made < per_camera) {
      const Eigen::Vector3d P_2 = test::random_visible_point(rig, k, SE3(), rng);
      const Eigen::Vector3d P_1 = inv.apply(P_2);
      Eigen::Vector2d uv_1, uv_2;
      if (!rig.project(k, SE3(), P_1, &uv_1) || !rig.model(k).in_image(uv_1, 5.0)) continue;
      if (!rig.project(k, SE3(), P_2, &uv_2)) continue;
      Sim3Correspondence c;
      c.camera_1 = c.camera_2 = static_cast<int>(k);
      c.uv_1 = uv_1 + 0.5 * Eigen::Vector2d(noise(rng), noise(rng));
      c.uv_2 = uv_2 + 0.5 * Eigen::Vector2d(noise(rng), noise(rng));
      // Map points are uncertain mostly in depth: 1% along the ray from their keyframe.
      c.P_1 = P_1 * (1.0 + 0.01 * noise(rng));
      c.P_2 = P_2 * (1.0 + 0.01 * noise(rng));
      s.correspondences.push_back(c);
      s.is_outlier.push_back(false);
      others.push_back(P_2);
      ++made;
    }
  }
  // Outliers: P_2 (and its pixel) belong to another point.
  for (std::size_t i = 0; i < s.correspondences.size(); ++i) {
    if (u(rng) >= outlier_fraction) continue;
    const std::size_t j = (i + 1 + static_cast<std::size_t>(u(rng) * (others.size() - 2))) % others.size();
    Sim3Correspondence& c = s.correspondences[i];
    c.P_2 = others[j];
    c.camera_2 = s.correspondences[j].camera_2;
    c.uv_2 = s.correspondences[j].uv_2;
    s.is_outlier[i] = true;
  }
  return s;
}

void expect_recovered(const Rig& rig, const Sim3Scenario& s, const Sim3SolverResult& r) {
  ASSERT_TRUE(r.success) << r.message;
  const double scale_error = std::abs(r.S_2_1.scale / s.truth.scale - 1.0);
  const double rotation_error_deg =
      r.S_2_1.T_target_source.quaternion().angularDistance(s.truth.T_target_source.quaternion()) * 180.0 / M_PI;
  const double translation_error =
      (r.S_2_1.T_target_source.translation() - s.truth.T_target_source.translation()).norm();
  int found = 0, true_inliers = 0, wrong = 0;
  for (std::size_t i = 0; i < s.is_outlier.size(); ++i) {
    if (!s.is_outlier[i]) {
      ++true_inliers;
      found += r.inlier[i];
    } else {
      wrong += r.inlier[i];
    }
  }
  std::printf(
      "%zu cameras, %zu pairs: scale error %.4f%%, rotation %.4f deg, translation %.2f mm, %d/%d inliers "
      "found, %d outliers kept, %d hypotheses, rms %.2f px\n",
      rig.size(), s.correspondences.size(), 100.0 * scale_error, rotation_error_deg, 1e3 * translation_error, found,
      true_inliers, wrong, r.iterations, r.rms_error_px);
  EXPECT_LT(scale_error, 0.005);
  EXPECT_LT(rotation_error_deg, 0.1);
  EXPECT_LT(translation_error, 0.005);
  EXPECT_GE(found, static_cast<int>(0.95 * true_inliers));
  EXPECT_LE(wrong, 1);
  EXPECT_EQ(r.num_inliers, found + wrong);
  EXPECT_LT(r.rms_error_px, 1.0);
}

TEST(Sim3Solver, RecoversAKnownSimilarityWithThirtyPercentOutliersOnAMixedRig) {
  const Rig rig = test::make_mixed_test_rig();
  const Sim3Scenario s = make_scenario(rig, 40, 0.3, 11);
  Sim3SolverOptions o;
  o.seed = 3;
  expect_recovered(rig, s, solve_sim3(rig, s.correspondences, o));
}

TEST(Sim3Solver, RecoversAKnownSimilarityThroughOneFisheye) {
  const Rig full = test::make_mixed_test_rig();
  Rig mono;
  mono.add_camera(full.camera(1));
  const Sim3Scenario s = make_scenario(mono, 80, 0.3, 12);
  Sim3SolverOptions o;
  o.seed = 4;
  const Sim3SolverResult r = solve_sim3(mono, s.correspondences, o);
  expect_recovered(mono, s, r);
  // The same seed gives the same answer.
  const Sim3SolverResult again = solve_sim3(mono, s.correspondences, o);
  EXPECT_EQ(again.S_2_1.scale, r.S_2_1.scale);
  EXPECT_EQ(again.inlier, r.inlier);
  EXPECT_EQ(again.iterations, r.iterations);
}

TEST(Sim3Solver, WithoutRefinementThe3dFitIsLooser) {
  // The reprojection refinement is what makes the answer tight: the 3-D least squares of map
  // points noisy in depth fits the pixels worse.
  const Rig rig = test::make_mixed_test_rig();
  const Sim3Scenario s = make_scenario(rig, 40, 0.3, 13);
  Sim3SolverOptions o;
  o.seed = 5;
  const Sim3SolverResult refined = solve_sim3(rig, s.correspondences, o);
  o.refine = false;
  const Sim3SolverResult raw = solve_sim3(rig, s.correspondences, o);
  ASSERT_TRUE(refined.success);
  ASSERT_TRUE(raw.success);
  EXPECT_LT(refined.rms_error_px, raw.rms_error_px);
}

TEST(Sim3Solver, RejectsTooFewAndDegenerateCorrespondencesCleanly) {
  const Rig rig = test::make_mixed_test_rig();
  const Sim3Scenario s = make_scenario(rig, 10, 0.0, 14);
  std::vector<Sim3Correspondence> two(s.correspondences.begin(), s.correspondences.begin() + 2);
  Sim3SolverResult r = solve_sim3(rig, two, Sim3SolverOptions());
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.message.empty());
  EXPECT_FALSE(solve_sim3(rig, {}, Sim3SolverOptions()).success);

  // Points on one line through keyframe 2's front camera: every minimal set is collinear.
  std::vector<Sim3Correspondence> line;
  const Sim3Transform inv = inverse(s.truth);
  for (int i = 0; i < 30; ++i) {
    Sim3Correspondence c;
    c.P_2 = rig.T_b_c(0) * Eigen::Vector3d(0.1 * i - 1.5, 0.05 * i - 0.5, 4.0);
    c.P_1 = inv.apply(c.P_2);
    ASSERT_TRUE(rig.project(0, SE3(), c.P_1, &c.uv_1));
    ASSERT_TRUE(rig.project(0, SE3(), c.P_2, &c.uv_2));
    line.push_back(c);
  }
  r = solve_sim3(rig, line, Sim3SolverOptions());
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("degenerate"), std::string::npos) << r.message;

  // One point repeated.
  std::vector<Sim3Correspondence> same(25, s.correspondences[0]);
  r = solve_sim3(rig, same, Sim3SolverOptions());
  EXPECT_FALSE(r.success);

  // Fewer inliers than asked for.
  Sim3SolverOptions strict;
  strict.min_inliers = 1000;
  r = solve_sim3(rig, s.correspondences, strict);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("inliers"), std::string::npos) << r.message;
}

TEST(Sim3Solver, BadCamerasValuesAndOptionsAreErrors) {
  const Rig rig = test::make_mixed_test_rig();
  Sim3Scenario s = make_scenario(rig, 5, 0.0, 15);
  std::vector<Sim3Correspondence> cs = s.correspondences;
  cs[3].camera_2 = 7;
  EXPECT_THROW(solve_sim3(rig, cs, Sim3SolverOptions()), Error);
  cs = s.correspondences;
  cs[2].P_1.x() = std::nan("");
  EXPECT_THROW(solve_sim3(rig, cs, Sim3SolverOptions()), Error);
  Sim3SolverOptions bad;
  bad.min_inliers = 2;
  EXPECT_THROW(solve_sim3(rig, s.correspondences, bad), Error);
}

}  // namespace
}  // namespace geoflow
