#include "sim/feature_sim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "common/error.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

FeatureScenarioOptions small_options(uint64_t seed) {
  FeatureScenarioOptions o;
  o.world = SimWorldKind::kRoom;
  o.rig = make_stereo_pinhole_rig();
  o.motion = MotionStyle::kHandheld;
  o.seconds = 4.0;
  o.keyframe_rate_hz = 5.0;
  o.num_landmarks = 400;
  o.seed = seed;
  return o;
}

TEST(FeatureSimTest, NoiseFreeObservationsReprojectExactly) {
  FeatureScenarioOptions o = small_options(3);
  o.observation.pixel_noise_sigma = 0.0;
  const FeatureScenario s = make_feature_scenario(o);
  ASSERT_EQ(s.keyframes.size(), 21u);  // 0, 0.2, ..., 4.0 s
  ASSERT_GT(s.observations.size(), 500u);
  for (const FeatureObservation& obs : s.observations) {
    EXPECT_FALSE(obs.is_outlier);
    EXPECT_EQ(obs.uv, obs.uv_true);
    Eigen::Vector2d uv;
    ASSERT_TRUE(s.rig.project(obs.camera, s.keyframes[obs.keyframe].T_w_b,
                              s.landmarks_w[obs.landmark], &uv));
    EXPECT_NEAR((uv - obs.uv).norm(), 0.0, 1e-12);
    // Independently of Rig::project: the back-projected bearing points at the landmark.
    Eigen::Vector3d bearing_b;
    ASSERT_TRUE(s.rig.bearing_in_body(obs.camera, obs.uv, &bearing_b));
    const SE3& T_w_b = s.keyframes[obs.keyframe].T_w_b;
    const Eigen::Vector3d to_landmark_b =
        T_w_b.inverse() * s.landmarks_w[obs.landmark] - s.rig.T_b_c(obs.camera).translation();
    EXPECT_NEAR((bearing_b - to_landmark_b.normalized()).norm(), 0.0, 1e-7);
    EXPECT_TRUE(s.rig.model(obs.camera).in_image(obs.uv, o.observation.image_border));
  }
}

TEST(FeatureSimTest, ScenarioIsConsistentAndDeterministic) {
  const FeatureScenarioOptions o = small_options(8);
  const FeatureScenario a = make_feature_scenario(o);
  const FeatureScenario b = make_feature_scenario(o);
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    EXPECT_EQ(a.observations[i].uv, b.observations[i].uv);
    EXPECT_EQ(a.observations[i].landmark, b.observations[i].landmark);
  }
  EXPECT_EQ(a.landmarks_w.size(), 400u);
  EXPECT_EQ(a.landmark_quads.size(), 400u);
  ASSERT_EQ(a.keyframe_b_g.size(), a.keyframes.size());
  ASSERT_EQ(a.keyframe_b_a.size(), a.keyframes.size());
  // Keyframes are the ground truth at their times; biases are the IMU's at those times.
  for (std::size_t f = 0; f < a.keyframes.size(); ++f) {
    const BodyState truth = a.trajectory->at(a.keyframes[f].t_ns);
    EXPECT_EQ(a.keyframes[f].T_w_b.translation(), truth.T_w_b.translation());
    bool found = false;
    for (std::size_t i = 0; i < a.imu.samples.size(); ++i) {
      if (a.imu.samples[i].t_ns == a.keyframes[f].t_ns) {
        EXPECT_EQ(a.keyframe_b_g[f], a.imu.b_g[i]);
        EXPECT_EQ(a.keyframe_b_a[f], a.imu.b_a[i]);
        found = true;
      }
    }
    EXPECT_TRUE(found);
  }
  EXPECT_GT(a.keyframe_b_g.front().norm(), 0.0);  // noisy IMU by default: non-zero biases
  // Ordered by keyframe, then camera, then landmark; every keyframe and camera sees landmarks.
  std::map<std::pair<int, int>, int> per_view;
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    const FeatureObservation& obs = a.observations[i];
    ++per_view[{obs.keyframe, obs.camera}];
    if (i > 0) {
      const FeatureObservation& prev = a.observations[i - 1];
      EXPECT_LT(std::make_tuple(prev.keyframe, prev.camera, prev.landmark),
                std::make_tuple(obs.keyframe, obs.camera, obs.landmark));
    }
  }
  EXPECT_EQ(per_view.size(), a.keyframes.size() * a.rig.size());
  for (const auto& [view, count] : per_view) EXPECT_GE(count, 10);
  // A different seed gives a different scenario.
  const FeatureScenario c = make_feature_scenario(small_options(9));
  EXPECT_NE(a.landmarks_w[0], c.landmarks_w[0]);
}

// A wall 5 m ahead of a camera at the origin, with a box between them.
TEST(FeatureSimTest, OccludedAndBackFacingLandmarksAreNotObserved) {
  World world;
  // Wall x = 5 facing -x (towards the camera): axis_u = -y, axis_v = z.
  world.quads.push_back(make_quad(Eigen::Vector3d(5, 4, -3), -Eigen::Vector3d::UnitY(),
                                  Eigen::Vector3d::UnitZ(), 8.0, 6.0, 1));
  add_box(&world, Eigen::Vector3d(2, -0.5, -0.5), Eigen::Vector3d(3, 0.5, 0.5), 10);
  const Rig rig = make_mono_pinhole_rig();
  BodyState kf;  // identity pose: camera looks along world x
  kf.T_w_b = SE3(Eigen::Matrix3d::Identity(), -rig.T_b_c(0).translation());  // camera at origin
  std::vector<Eigen::Vector3d> landmarks = {
      {5.0, 0.0, 0.0},    // 0: on the wall behind the box: occluded
      {5.0, 2.0, 0.0},    // 1: on the wall, clear line of sight
      {2.0, 0.1, 0.2},    // 2: on the box's front face (x = 2): visible
      {3.0, 0.1, 0.2},    // 3: on the box's back face (x = 3): faces away
      {5.0, 0.3, -0.2},   // 4: behind the box as well
      {5.0, 0.0, 1.5},    // 5: above the box's shadow: visible
  };
  // Quads: 0 wall; box sides in order -y, +x, +y, -x (add_box goes counter-clockwise), top.
  int front_face = -1, back_face = -1;
  for (int q = 1; q < static_cast<int>(world.quads.size()); ++q) {
    if (world.quads[q].normal().isApprox(-Eigen::Vector3d::UnitX())) front_face = q;
    if (world.quads[q].normal().isApprox(Eigen::Vector3d::UnitX())) back_face = q;
  }
  ASSERT_GE(front_face, 0);
  ASSERT_GE(back_face, 0);
  const std::vector<int> quads = {0, 0, front_face, back_face, 0, 0};
  ObservationOptions options;
  options.pixel_noise_sigma = 0.0;
  const std::vector<FeatureObservation> obs =
      observe_landmarks(world, rig, {kf}, landmarks, quads, options, 1);
  std::set<int> seen;
  for (const FeatureObservation& o : obs) seen.insert(o.landmark);
  EXPECT_EQ(seen, (std::set<int>{1, 2, 5}));
  // The same with unknown quads (free-floating landmarks): occlusion still applies.
  const std::vector<FeatureObservation> obs_free =
      observe_landmarks(world, rig, {kf}, {landmarks[0], landmarks[1]}, {}, options, 1);
  ASSERT_EQ(obs_free.size(), 1u);
  EXPECT_EQ(obs_free[0].landmark, 1);
  // Without the box, landmark 0 is visible.
  World open;
  open.quads.push_back(world.quads[0]);
  Eigen::Vector2d uv;
  EXPECT_TRUE(landmark_visible(open, rig, 0, kf.T_w_b, landmarks[0], 0, options, &uv));
  EXPECT_FALSE(landmark_visible(world, rig, 0, kf.T_w_b, landmarks[0], 0, options, &uv));
  // Range limits apply.
  options.max_range = 4.0;
  EXPECT_FALSE(landmark_visible(open, rig, 0, kf.T_w_b, landmarks[0], 0, options, &uv));
}

TEST(FeatureSimTest, OutlierFractionAndNoiseLevelHonoured) {
  FeatureScenarioOptions o = small_options(5);
  o.num_landmarks = 1500;
  o.observation.outlier_fraction = 0.15;
  o.observation.pixel_noise_sigma = 0.8;
  o.observation.num_octaves = 4;
  const FeatureScenario s = make_feature_scenario(o);
  const std::size_t n = s.observations.size();
  ASSERT_GT(n, 2000u);
  std::size_t outliers = 0;
  double sum_sq = 0.0;
  std::size_t inliers = 0;
  std::map<int, int> octaves;
  for (const FeatureObservation& obs : s.observations) {
    ++octaves[obs.octave];
    EXPECT_TRUE(s.rig.model(obs.camera).in_image(obs.uv_true, o.observation.image_border));
    if (obs.is_outlier) {
      ++outliers;
      EXPECT_TRUE(s.rig.model(obs.camera).in_image(obs.uv, o.observation.image_border));
      EXPECT_GT((obs.uv - obs.uv_true).norm(), 20.0);
    } else {
      const double sigma = 0.8 * std::pow(1.2, obs.octave);
      sum_sq += (obs.uv - obs.uv_true).squaredNorm() / (sigma * sigma);
      ++inliers;
    }
  }
  EXPECT_EQ(outliers, static_cast<std::size_t>(std::llround(0.15 * n)));
  // Residuals normalised by their octave's sigma have unit variance per coordinate.
  const double normalised_variance = sum_sq / (2.0 * inliers);
  EXPECT_NEAR(normalised_variance, 1.0, 0.06);
  EXPECT_EQ(octaves.size(), 4u);
  EXPECT_GT(octaves[0], octaves[3]);
}

TEST(FeatureSimTest, CorridorWithFisheyeRig) {
  FeatureScenarioOptions o;
  o.world = SimWorldKind::kCorridorLoop;
  o.rig = make_rig3_fisheye();
  o.motion = MotionStyle::kAggressive;
  o.seconds = 6.0;
  o.keyframe_rate_hz = 2.0;
  o.num_landmarks = 1500;
  o.seed = 2;
  const FeatureScenario s = make_feature_scenario(o);
  EXPECT_EQ(s.keyframes.size(), 13u);
  std::map<int, int> per_camera;
  for (const FeatureObservation& obs : s.observations) {
    ++per_camera[obs.camera];
    // Fisheye observations may lie beyond 90 deg from the optical axis, but always in range.
    const SE3 T_w_c = s.keyframes[obs.keyframe].T_w_b * s.rig.T_b_c(obs.camera);
    const double range = (s.landmarks_w[obs.landmark] - T_w_c.translation()).norm();
    EXPECT_GE(range, o.observation.min_range);
    EXPECT_LE(range, o.observation.max_range);
  }
  EXPECT_EQ(per_camera.size(), 3u);
  for (const auto& [camera, count] : per_camera) EXPECT_GT(count, 100) << "camera " << camera;
}

TEST(FeatureSimTest, RejectsBadOptions) {
  FeatureScenarioOptions o = small_options(1);
  o.rig = Rig();
  EXPECT_THROW(make_feature_scenario(o), Error);
  o = small_options(1);
  o.keyframe_rate_hz = 0.0;
  EXPECT_THROW(make_feature_scenario(o), Error);
  o = small_options(1);
  o.observation.outlier_fraction = 1.5;
  EXPECT_THROW(make_feature_scenario(o), Error);
  o = small_options(1);
  o.num_landmarks = -4;
  EXPECT_THROW(make_feature_scenario(o), Error);
  o = small_options(1);
  o.observation.min_range = 5.0;
  o.observation.max_range = 1.0;
  EXPECT_THROW(make_feature_scenario(o), Error);
}

}  // namespace
}  // namespace geoflow
