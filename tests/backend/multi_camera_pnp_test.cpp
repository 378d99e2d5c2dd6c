// Multi-camera PnP on feature-level simulator observations of a three-fisheye rig: exact pose
// without noise, millimetres with 1 px noise, 30 % outliers, a camera without correspondences,
// the central (one camera) case, determinism for a seed and clean failures.
#include "backend/multi_camera_pnp.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "common/error.h"
#include "sim/feature_sim.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct PnpScene {
  FeatureScenario scenario;
  SE3 T_w_b;
  std::vector<PnpCorrespondence> correspondences;
  std::vector<bool> is_outlier;
};

// Observations of the first keyframe of a room scenario (at most max_count, spread over the
// three cameras in the simulator's order), with noise sigma and the given outlier fraction
// (outliers: random pixels, drawn by the simulator).
PnpScene make_scene(double noise_px, double outlier_fraction, uint64_t seed, std::size_t max_count = 300) {
  FeatureScenarioOptions o;
  o.world = SimWorldKind::kRoom;
  o.rig = make_rig3_fisheye();
  o.seconds = 0.5;
  o.keyframe_rate_hz = 2.0;
  o.num_landmarks = 1500;
  o.observation.pixel_noise_sigma = noise_px;
  o.observation.outlier_fraction = outlier_fraction;
  o.seed = seed;
  PnpScene scene{make_feature_scenario(o), SE3(), {}, {}};
  scene.T_w_b = scene.scenario.keyframes[0].T_w_b;
  // Every third observation of keyframe 0 first, so a cap keeps all cameras.
  std::vector<const FeatureObservation*> first;
  for (const FeatureObservation& ob : scene.scenario.observations) {
    if (ob.keyframe == 0) first.push_back(&ob);
  }
  const std::size_t stride = std::max<std::size_t>(1, first.size() / max_count);
  for (std::size_t i = 0; i < first.size() && scene.correspondences.size() < max_count; i += stride) {
    const FeatureObservation& ob = *first[i];
    PnpCorrespondence c;
    c.camera = ob.camera;
    if (!scene.scenario.rig.model(static_cast<std::size_t>(ob.camera)).unproject(ob.uv, &c.bearing_c))
      continue;
    c.bearing_c.normalize();
    c.P_w = scene.scenario.landmarks_w[static_cast<std::size_t>(ob.landmark)];
    scene.correspondences.push_back(c);
    scene.is_outlier.push_back(ob.is_outlier);
  }
  return scene;
}

double position_error(const SE3& a, const SE3& b) { return (a.translation() - b.translation()).norm(); }
double rotation_error(const SE3& a, const SE3& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
}

// Inlier flags against the simulator's outlier flags: count of true outliers called inliers.
int outliers_accepted(const PnpScene& s, const MultiCameraPnpResult& r) {
  int n = 0;
  for (std::size_t i = 0; i < r.inlier.size(); ++i) n += (r.inlier[i] && s.is_outlier[i]) ? 1 : 0;
  return n;
}

TEST(MultiCameraPnp, ExactPoseWithoutNoiseDespite30PercentOutliers) {
  const PnpScene s = make_scene(0.0, 0.3, 11);
  ASSERT_GE(s.correspondences.size(), 250u);
  int per_camera[3] = {0, 0, 0}, outliers = 0;
  for (std::size_t i = 0; i < s.correspondences.size(); ++i) {
    ++per_camera[s.correspondences[i].camera];
    outliers += s.is_outlier[i] ? 1 : 0;
  }
  for (int k = 0; k < 3; ++k) ASSERT_GT(per_camera[k], 30) << "camera " << k;
  ASSERT_GT(outliers, static_cast<int>(0.25 * s.correspondences.size()));

  MultiCameraPnpOptions o;
  o.seed = 3;
  const MultiCameraPnpResult r = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o);
  // Mean time over a few solves with other seeds (reported, not asserted).
  constexpr int kRuns = 20;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kRuns; ++i) {
    MultiCameraPnpOptions oi = o;
    oi.seed = 100 + static_cast<uint64_t>(i);
    EXPECT_TRUE(solve_multi_camera_pnp(s.scenario.rig, s.correspondences, oi).success);
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / kRuns;
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_FALSE(r.central);
  EXPECT_LT(position_error(r.T_w_b, s.T_w_b), 1e-6);
  EXPECT_LT(rotation_error(r.T_w_b, s.T_w_b), 1e-6);
  EXPECT_EQ(outliers_accepted(s, r), 0);
  EXPECT_EQ(r.num_inliers, static_cast<int>(s.correspondences.size()) - outliers);
  int sum = 0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(r.inliers_per_camera[static_cast<std::size_t>(k)], 20);
    sum += r.inliers_per_camera[static_cast<std::size_t>(k)];
  }
  EXPECT_EQ(sum, r.num_inliers);
  std::printf("multi-camera PnP: %zu correspondences (%d outliers), %d hypotheses, %.2f ms per solve\n",
              s.correspondences.size(), outliers, r.iterations, ms);
}

TEST(MultiCameraPnp, MillimetresWithOnePixelNoise) {
  const PnpScene s = make_scene(1.0, 0.3, 12);
  ASSERT_GE(s.correspondences.size(), 250u);
  MultiCameraPnpOptions o;
  o.seed = 4;
  const MultiCameraPnpResult r = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o);
  ASSERT_TRUE(r.success) << r.message;
  const double dp = position_error(r.T_w_b, s.T_w_b), dr = rotation_error(r.T_w_b, s.T_w_b);
  std::printf("1 px noise: position error %.2f mm, rotation error %.3f deg, %d inliers\n", dp * 1e3,
              dr * 180.0 / kPi, r.num_inliers);
  EXPECT_LT(dp, 0.01);
  EXPECT_LT(dr, 0.3 * kPi / 180.0);
  // 0.01 rad is ~1.9 px at the image centre: a 1 px (per axis) noise keeps ~80 % inside.
  int true_inliers = 0;
  for (bool outlier : s.is_outlier) true_inliers += outlier ? 0 : 1;
  EXPECT_GT(r.num_inliers, static_cast<int>(0.7 * true_inliers));
  EXPECT_LE(outliers_accepted(s, r), 3);  // random pixels rarely land within 2 px of the truth
}

TEST(MultiCameraPnp, WorksWhenOneCameraHasNoCorrespondences) {
  PnpScene s = make_scene(0.5, 0.3, 13);
  std::vector<PnpCorrespondence> without_2;
  std::vector<bool> outlier;
  for (std::size_t i = 0; i < s.correspondences.size(); ++i) {
    if (s.correspondences[i].camera == 2) continue;
    without_2.push_back(s.correspondences[i]);
    outlier.push_back(s.is_outlier[i]);
  }
  s.correspondences = without_2;
  s.is_outlier = outlier;
  const MultiCameraPnpResult r = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, {});
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_FALSE(r.central);
  EXPECT_EQ(r.inliers_per_camera[2], 0);
  EXPECT_GT(r.inliers_per_camera[0], 10);
  EXPECT_GT(r.inliers_per_camera[1], 10);
  EXPECT_LT(position_error(r.T_w_b, s.T_w_b), 0.01);
  EXPECT_LT(rotation_error(r.T_w_b, s.T_w_b), 0.3 * kPi / 180.0);
}

TEST(MultiCameraPnp, SingleCameraUsesTheCentralSolver) {
  PnpScene s = make_scene(0.0, 0.3, 14, 1000);
  std::vector<PnpCorrespondence> only_1;
  for (const PnpCorrespondence& c : s.correspondences) {
    if (c.camera == 1) only_1.push_back(c);
  }
  ASSERT_GE(only_1.size(), 40u);
  const MultiCameraPnpResult r = solve_multi_camera_pnp(s.scenario.rig, only_1, {});
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_TRUE(r.central);
  EXPECT_EQ(r.inliers_per_camera[0] + r.inliers_per_camera[2], 0);
  EXPECT_LT(position_error(r.T_w_b, s.T_w_b), 1e-6);
  EXPECT_LT(rotation_error(r.T_w_b, s.T_w_b), 1e-6);
}

TEST(MultiCameraPnp, DeterministicForASeed) {
  const PnpScene s = make_scene(1.0, 0.3, 15);
  MultiCameraPnpOptions o;
  o.seed = 77;
  const MultiCameraPnpResult a = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o);
  const MultiCameraPnpResult b = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o);
  ASSERT_TRUE(a.success && b.success);
  EXPECT_EQ(a.inlier, b.inlier);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.T_w_b.matrix(), b.T_w_b.matrix());  // bit-identical
  // Another seed draws other samples but finds the same pose (to the noise level).
  o.seed = 78;
  const MultiCameraPnpResult c = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o);
  ASSERT_TRUE(c.success);
  EXPECT_LT(position_error(a.T_w_b, c.T_w_b), 0.005);
}

TEST(MultiCameraPnp, DegenerateInputFailsCleanly) {
  const PnpScene s = make_scene(0.0, 0.0, 16);
  for (std::size_t n : {0u, 1u, 2u, 3u}) {
    const std::vector<PnpCorrespondence> few(s.correspondences.begin(), s.correspondences.begin() + n);
    MultiCameraPnpResult r;
    EXPECT_NO_THROW(r = solve_multi_camera_pnp(s.scenario.rig, few, {}));
    EXPECT_FALSE(r.success) << n;
    EXPECT_FALSE(r.message.empty());
    EXPECT_EQ(r.inlier.size(), n);
  }
  // Consensus below min_inliers is a failure too.
  MultiCameraPnpOptions o;
  o.min_inliers = 100000;
  const MultiCameraPnpResult r = solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.message.empty());
}

TEST(MultiCameraPnp, InvalidInputThrows) {
  const PnpScene s = make_scene(0.0, 0.0, 17, 20);
  std::vector<PnpCorrespondence> bad = s.correspondences;
  bad[3].camera = 3;  // the rig has 3 cameras
  EXPECT_THROW(solve_multi_camera_pnp(s.scenario.rig, bad, {}), Error);
  bad = s.correspondences;
  bad[5].bearing_c *= 2.0;
  EXPECT_THROW(solve_multi_camera_pnp(s.scenario.rig, bad, {}), Error);
  bad = s.correspondences;
  bad[0].P_w.x() = std::nan("");
  EXPECT_THROW(solve_multi_camera_pnp(s.scenario.rig, bad, {}), Error);
  MultiCameraPnpOptions o;
  o.max_angle_rad = 0.0;
  EXPECT_THROW(solve_multi_camera_pnp(s.scenario.rig, s.correspondences, o), Error);
}

}  // namespace
}  // namespace geoflow
