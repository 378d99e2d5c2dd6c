// The metric basis of the rendered corridor-loop-rig3 rig: single multi-frames triangulated
// across the overlapping fisheyes and placed with the ground-truth pose land on the corridor's
// surfaces at their true range. A wrong baseline, camera model or rendering convention would
// show here as a range bias; the lap's scale error (loop_closure_test.cpp) is not from this.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "features/orb/orb_frontend.h"
#include "features/valid_mask.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "map/map.h"
#include "mapping/keyframe_builder.h"
#include "mapping/triangulator.h"
#include "sim/sequence_presets.h"
#include "system/frontend_options.h"
#include "system/rig_defaults.h"
#include "system/sim_sequences.h"
#include "system/system.h"
#include "system/timing_stats.h"

namespace geoflow {
namespace {

TEST(CorridorMetric, CrossCameraPointsLieOnTheSurfacesAtTheirTrueRange) {
  SequenceOptions options;
  options.seconds = 45.0;
  options.seed = 1;
  options.image_scale = 0.5;
  test::SimSequenceRequest request;
  request.preset = "corridor-loop-rig3";
  request.seconds = options.seconds;
  request.seed = options.seed;
  request.image_scale = options.image_scale;
  const std::string dataset = test::sim_sequence(request);
  const SequenceSpec spec = make_sequence_preset("corridor-loop-rig3", options);

  SystemConfig config = load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/sim_corridor_loop_rig3.yaml");
  std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, config.reader_options());
  const SystemSensors sensors = sensors_from_reader(*reader);
  config = adapt_config_to_rig(config, sensors.rig);
  auto rig = std::make_shared<const Rig>(sensors.rig);
  const OrbFrontend orb(orb_options_from_config(config.features));
  std::vector<cv::Mat> masks;
  for (std::size_t k = 0; k < rig->size(); ++k) masks.push_back(make_valid_mask(rig->model(k), 0));
  const KeyFrameBuilder builder(rig, &orb);
  TriangulatorOptions triangulation;
  triangulation.epipolar_threshold_deg = config.tracking.epipolar_threshold_deg;
  const Triangulator triangulator(rig, &orb, triangulation);
  ASSERT_EQ(triangulator.overlapping_pairs().size(), 3u);  // 190 deg lenses: each pair overlaps

  // Every 2 s of the lap (straights and corners): range along camera ci's ray vs the world's.
  std::vector<double> relative;
  MultiFrame input;
  int64_t track = 0;
  while (reader->next(&input)) {
    if (input.index % 40 != 20) continue;
    Frame frame;
    frame.index = input.index;
    frame.t_ns = input.t_ns;
    frame.T_w_b = spec.trajectory->at(input.t_ns).T_w_b;
    for (std::size_t k = 0; k < rig->size(); ++k) {
      FeatureSet features;
      orb.extract(input.images[k], masks[k], &features);
      FrameCamera cam;
      cam.keypoints = features.keypoints;
      cam.descriptors = features.descriptors;
      cam.image = input.images[k];
      for (std::size_t i = 0; i < cam.keypoints.size(); ++i) cam.track_ids.push_back(track++);
      cam.point_ids.assign(cam.keypoints.size(), kNoMapPoint);
      cam.inlier.assign(cam.keypoints.size(), true);
      cam.depth.assign(cam.keypoints.size(), 0.0f);
      frame.cameras.push_back(cam);
    }
    Map map;
    map.set_rig(rig);
    const KeyFrameId id = builder.insert(frame, &map);
    triangulator.triangulate_across_cameras(&map, id);
    for (MapPointId pid : map.point_ids()) {
      const MapPoint& p = *map.point(pid);
      const std::size_t c = static_cast<std::size_t>(p.observations.front().camera);
      const Eigen::Vector3d centre = frame.T_w_b * rig->T_b_c(c).translation();
      const Eigen::Vector3d ray = p.P_w - centre;
      RayHit hit;
      if (!spec.world.intersect(centre, ray.normalized(), &hit)) continue;
      relative.push_back(ray.norm() / hit.distance - 1.0);
    }
  }
  ASSERT_GT(relative.size(), 200u);
  const double median = quantile(relative, 0.5);
  std::printf("cross-camera points %zu: range error median %+.4f, p25 %+.4f, p75 %+.4f\n", relative.size(),
              median, quantile(relative, 0.25), quantile(relative, 0.75));
  // Unbiased to 2 %: a baseline or model error of that size would be a 2 % scale error.
  EXPECT_LT(std::abs(median), 0.02);
  EXPECT_LT(quantile(relative, 0.75) - quantile(relative, 0.25), 0.25);
}

}  // namespace
}  // namespace geoflow
