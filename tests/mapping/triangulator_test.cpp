#include "mapping/triangulator.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "mapping/keyframe_builder.h"
#include "mapping/sim_frames.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

FeatureScenarioOptions scenario_options(Rig rig, double seconds, double noise, uint64_t seed) {
  FeatureScenarioOptions o;
  o.rig = std::move(rig);
  o.seconds = seconds;
  o.keyframe_rate_hz = 10.0;
  o.num_landmarks = 1500;
  o.observation.pixel_noise_sigma = noise;
  o.seed = seed;
  return o;
}

struct TrackResult {
  std::vector<double> errors;          // after refine_point, metres
  std::vector<double> parallax_deg;    // largest ray angle over the point's views
  TriangulationStats stats;
  int refined = 0;
};

// Keyframes at the true poses; after each, the tracks of the new keyframe are triangulated
// against all earlier ones; known points are attached as the tracker would. At the end every
// point is re-triangulated over all its views.
TrackResult triangulate_sequence(double seconds, double noise) {
  const FeatureScenario s = make_feature_scenario(scenario_options(make_mono_pinhole_rig(), seconds, noise, 3));
  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  KeyFrameBuilder builder(rig, nullptr);
  Triangulator triangulator(rig, nullptr);
  EXPECT_FALSE(triangulator.has_overlap());
  TrackResult result;
  std::vector<KeyFrameId> ids;
  for (int k = 0; k < static_cast<int>(s.keyframes.size()); ++k) {
    Frame f = test::make_frame(s, k, nullptr, {});
    test::attach_known_points(map, &f);
    const KeyFrameId id = builder.insert(f, &map);
    triangulator.triangulate_tracks(&map, id, ids, &result.stats);
    ids.push_back(id);
  }
  for (MapPointId pid : map.point_ids()) {
    result.refined += triangulator.refine_point(&map, pid) ? 1 : 0;
    const MapPoint& p = *map.point(pid);
    result.errors.push_back((p.P_w - s.landmarks_w[static_cast<std::size_t>(test::landmark_of(map, p))]).norm());
    std::vector<SE3> poses;
    std::vector<Eigen::Vector3d> bearings;
    for (const PointObservation& o : p.observations) {
      const KeyFrame& kf = *map.keyframe(o.keyframe);
      Eigen::Vector3d f;
      rig->model(0).unproject(kf.cameras[0].features.keypoints[static_cast<std::size_t>(o.keypoint)].uv.cast<double>(), &f);
      poses.push_back(kf.T_w_b * rig->T_b_c(0));
      bearings.push_back(f);
    }
    TriangulationResult r;
    measure_triangulation(poses, bearings, p.P_w, &r);
    result.parallax_deg.push_back(r.parallax_rad * 180.0 / 3.14159265358979323846);
  }
  return result;
}

TEST(TriangulatorTest, NoiseFreeTracksAreExact) {
  const TrackResult r = triangulate_sequence(3.0, 0.0);
  ASSERT_GT(r.errors.size(), 200u);
  EXPECT_LT(percentile(r.errors, 1.0), 1e-4);  // keypoints are float pixels
  EXPECT_EQ(r.stats.rejected_geometry, 0);
  EXPECT_EQ(r.refined, static_cast<int>(r.errors.size()));
}

TEST(TriangulatorTest, SimulatedTracksRecoverLandmarksWithinACentimetre) {
  const TrackResult r = triangulate_sequence(6.0, 0.5);
  std::vector<double> wide;  // points whose views span >= 8 degrees
  for (std::size_t i = 0; i < r.errors.size(); ++i) {
    if (r.parallax_deg[i] >= 8.0) wide.push_back(r.errors[i]);
  }
  std::printf("points %zu (wide %zu), tracks tried %d parallax-rejected %d geometry-rejected %d; "
              "error median %.4f p90 %.4f, wide median %.4f p90 %.4f m\n",
              r.errors.size(), wide.size(), r.stats.tracks_tried, r.stats.rejected_parallax,
              r.stats.rejected_geometry, percentile(r.errors, 0.5), percentile(r.errors, 0.9),
              percentile(wide, 0.5), percentile(wide, 0.9));
  ASSERT_GT(wide.size(), 150u);
  EXPECT_LT(percentile(wide, 0.5), 0.01);
  EXPECT_LT(percentile(wide, 0.9), 0.03);
  EXPECT_LT(percentile(r.errors, 0.5), 0.02);
}

TEST(TriangulatorTest, CrossCameraPointsOnTheStereoRigAreMetric) {
  const FeatureScenario s = make_feature_scenario(scenario_options(make_stereo_pinhole_rig(), 0.5, 0.5, 4));
  auto rig = std::make_shared<Rig>(s.rig);
  test::SyntheticDescriptors descriptors(s.landmarks_w.size(), 5);
  Map map;
  map.set_rig(rig);
  KeyFrameBuilder builder(rig, nullptr);
  Triangulator triangulator(rig, nullptr);
  ASSERT_EQ(triangulator.overlapping_pairs().size(), 1u);
  TriangulationStats stats;
  const KeyFrameId id = builder.insert(test::make_frame(s, 0, &descriptors, {}), &map);
  triangulator.triangulate_across_cameras(&map, id, &stats);
  int wrong = 0;
  std::vector<double> rel;
  for (MapPointId pid : map.point_ids()) {
    const MapPoint& p = *map.point(pid);
    const KeyFrame& kf = *map.keyframe(id);
    const int l0 = static_cast<int>(kf.cameras[0].track_ids[static_cast<std::size_t>(p.observations[0].keypoint)] % 10'000'000);
    const int l1 = static_cast<int>(kf.cameras[1].track_ids[static_cast<std::size_t>(p.observations[1].keypoint)] % 10'000'000);
    if (l0 != l1) {
      ++wrong;
      continue;
    }
    const Eigen::Vector3d c = kf.T_w_b * rig->T_b_c(0).translation();
    const Eigen::Vector3d& truth = s.landmarks_w[static_cast<std::size_t>(l0)];
    rel.push_back((p.P_w - c).norm() / (truth - c).norm() - 1.0);
  }
  std::printf("matches %d points %d wrong %d parallax %d geometry %d; rel median %.4f p10 %.4f p90 %.4f\n",
              stats.cross_camera_matches, stats.cross_camera_points, wrong, stats.rejected_parallax,
              stats.rejected_geometry, percentile(rel, 0.5), percentile(rel, 0.1), percentile(rel, 0.9));
  // The right landmark every time, and distances unbiased: the rig's baseline sets the scale.
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(rel.size(), 250u);
  EXPECT_LT(std::abs(percentile(rel, 0.5)), 0.02);
  EXPECT_LT(percentile(rel, 0.9), 0.15);
  EXPECT_GT(percentile(rel, 0.1), -0.15);
}

}  // namespace
}  // namespace geoflow
