// Neighbour fusion on a feature-level scenario whose keyframes triangulated half of the
// landmarks anew each time: the duplicates of the newest keyframe and its neighbours become one
// point each, and no two landmarks are ever merged.
#include "mapping/neighbour_fusion.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "mapping/sim_frames.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

constexpr int kKeyframes = 5;

struct DuplicateMap {
  FeatureScenario scenario;
  std::shared_ptr<Rig> rig;
  Map map;
  std::vector<KeyFrameId> ids;
};

int landmark_of_observation(const Map& map, const PointObservation& o) {
  const KeyFrameCamera& cam = map.keyframe(o.keyframe)->cameras[static_cast<std::size_t>(o.camera)];
  return static_cast<int>(cam.track_ids[static_cast<std::size_t>(o.keypoint)] % 10'000'000);
}

// Keyframe k keeps the points of keyframe k - 1 for the even landmarks (so consecutive keyframes
// are covisible) and makes a point of its own, 1 mm off the truth, for every odd one.
void build(DuplicateMap* d) {
  FeatureScenarioOptions o;
  o.rig = make_rig3_fisheye();
  o.seconds = 1.0;
  o.keyframe_rate_hz = kKeyframes;
  o.num_landmarks = 800;
  o.observation.pixel_noise_sigma = 0.5;
  o.seed = 3;
  d->scenario = make_feature_scenario(o);
  d->rig = std::make_shared<Rig>(d->scenario.rig);
  d->map.set_rig(d->rig);
  test::SyntheticDescriptors descriptors(d->scenario.landmarks_w.size(), 11);
  test::FrameOptions fo;
  fo.with_imu = false;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::map<int, MapPointId> previous_points;  // landmark -> point, of the previous keyframe
  for (int k = 0; k < kKeyframes && k < static_cast<int>(d->scenario.keyframes.size()); ++k) {
    const Frame f = test::make_frame(d->scenario, k, &descriptors, fo);
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = f.t_ns;
    kf->T_w_b = f.T_w_b;
    for (std::size_t c = 0; c < f.cameras.size(); ++c) {
      KeyFrameCamera cam;
      cam.features.keypoints = f.cameras[c].keypoints;
      cam.features.descriptors = f.cameras[c].descriptors;
      cam.features.levels = 8;
      cam.features.scale_factor = 1.2f;
      cam.features.image_width = d->rig->model(c).width();
      cam.features.image_height = d->rig->model(c).height();
      cam.track_ids = f.cameras[c].track_ids;
      cam.resize_associations();
      kf->cameras.push_back(std::move(cam));
    }
    const KeyFrameId id = d->map.add_keyframe(std::move(kf));
    std::map<int, MapPointId> points;
    const KeyFrame& added = *d->map.keyframe(id);
    for (std::size_t c = 0; c < added.cameras.size(); ++c) {
      for (std::size_t i = 0; i < added.cameras[c].size(); ++i) {
        const int landmark = static_cast<int>(added.cameras[c].track_ids[i] % 10'000'000);
        auto known = points.find(landmark);
        if (known == points.end() && landmark % 2 == 0) {
          auto before = previous_points.find(landmark);
          if (before != previous_points.end()) known = points.emplace(landmark, before->second).first;
        }
        if (known == points.end()) {
          auto p = std::make_unique<MapPoint>();
          p->P_w = d->scenario.landmarks_w[static_cast<std::size_t>(landmark)] +
                   Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
          p->first_keyframe = id;
          known = points.emplace(landmark, d->map.add_point(std::move(p))).first;
        }
        d->map.add_observation(known->second, id, static_cast<int>(c), static_cast<int>(i));
      }
    }
    previous_points = points;
    d->ids.push_back(id);
  }
}

// Good points of the map whose observations name more than one landmark.
int mixed_points(const Map& map) {
  int mixed = 0;
  for (MapPointId pid : map.point_ids()) {
    std::set<int> landmarks;
    for (const PointObservation& o : map.point(pid)->observations) landmarks.insert(landmark_of_observation(map, o));
    if (landmarks.size() > 1) ++mixed;
  }
  return mixed;
}

TEST(NeighbourFusionTest, DuplicatesOfTheNewestKeyframeBecomeOnePointAndLandmarksStayApart) {
  DuplicateMap d;
  build(&d);
  ASSERT_EQ(d.ids.size(), static_cast<std::size_t>(kKeyframes));
  const OrbFrontend orb{OrbOptions()};
  const std::size_t points_before = d.map.num_points();
  const KeyFrameId newest = d.ids.back();

  // Odd landmarks of the newest keyframe that an older keyframe sees too: duplicated now.
  std::map<int, std::set<MapPointId>> copies;
  for (MapPointId pid : d.map.point_ids()) {
    const PointObservation& o = d.map.point(pid)->observations.front();
    const int landmark = landmark_of_observation(d.map, o);
    if (landmark % 2 == 1) copies[landmark].insert(pid);
  }
  std::set<int> duplicated;
  for (const KeyFrameCamera& cam : d.map.keyframe(newest)->cameras) {
    for (std::size_t i = 0; i < cam.size(); ++i) {
      const int landmark = static_cast<int>(cam.track_ids[i] % 10'000'000);
      if (landmark % 2 == 1 && copies[landmark].size() > 1) duplicated.insert(landmark);
    }
  }
  ASSERT_GT(duplicated.size(), 100u);

  const NeighbourFusionReport report = fuse_with_neighbours(&d.map, *d.rig, orb, newest, NeighbourFusionOptions());
  std::printf("fusion: %d targets, %d fused, %d observations added; points %zu -> %zu; %zu duplicated landmarks\n",
              report.targets, report.fused, report.observations_added, points_before, d.map.num_points(),
              duplicated.size());
  EXPECT_EQ(report.targets, kKeyframes - 1);
  EXPECT_EQ(mixed_points(d.map), 0);

  // Each duplicated landmark is one point now in every keyframe that sees it.
  int merged = 0;
  for (int landmark : duplicated) {
    std::set<MapPointId> seen;
    for (KeyFrameId id : d.ids) {
      const KeyFrame& kf = *d.map.keyframe(id);
      for (const KeyFrameCamera& cam : kf.cameras) {
        for (std::size_t i = 0; i < cam.size(); ++i) {
          if (cam.track_ids[i] % 10'000'000 == landmark && cam.point_ids[i] != kNoMapPoint) seen.insert(cam.point_ids[i]);
        }
      }
    }
    if (seen.size() == 1) ++merged;
  }
  EXPECT_GE(merged, static_cast<int>(0.9 * static_cast<double>(duplicated.size())));
  EXPECT_EQ(static_cast<std::size_t>(report.fused), points_before - d.map.num_points());

  // A second pass finds nothing left to fuse.
  const NeighbourFusionReport again = fuse_with_neighbours(&d.map, *d.rig, orb, newest, NeighbourFusionOptions());
  EXPECT_LE(again.fused, report.fused / 20);
}

TEST(NeighbourFusionTest, DisabledChangesNothingAndBadOptionsAreRefused) {
  DuplicateMap d;
  build(&d);
  const OrbFrontend orb{OrbOptions()};
  const std::size_t points = d.map.num_points();
  NeighbourFusionOptions off;
  off.enabled = false;
  const NeighbourFusionReport report = fuse_with_neighbours(&d.map, *d.rig, orb, d.ids.back(), off);
  EXPECT_EQ(report.fused + report.observations_added + report.targets, 0);
  EXPECT_EQ(d.map.num_points(), points);
  NeighbourFusionOptions bad;
  bad.first_level = -1;
  EXPECT_THROW(fuse_with_neighbours(&d.map, *d.rig, orb, d.ids.back(), bad), Error);
  EXPECT_THROW(fuse_with_neighbours(nullptr, *d.rig, orb, d.ids.back(), NeighbourFusionOptions()), Error);
}

}  // namespace
}  // namespace geoflow
