#include "loop/loop_fusion.h"

#include <cmath>
#include <mutex>
#include <set>
#include <vector>

#include "common/error.h"

namespace geoflow {
namespace {

std::vector<KeyFrameId> side_of(const Map& map, KeyFrameId centre, const LoopFusionOptions& o) {
  std::vector<KeyFrameId> side = {centre};
  for (const auto& [id, shared] : map.covisible_keyframes(centre, o.neighbourhood_min_shared)) {
    (void)shared;
    if (o.max_keyframes_per_side > 0 && static_cast<int>(side.size()) >= o.max_keyframes_per_side) break;
    side.push_back(id);
  }
  return side;
}

}  // namespace

PointFusion take_old_point(Map* map, KeyFrameId keyframe, int camera, int keypoint, MapPointId old) {
  const MapPoint* target = map->point(old);
  if (target == nullptr || target->bad) return PointFusion::kNone;
  KeyFrameCamera& cam = map->keyframe(keyframe)->cameras[static_cast<std::size_t>(camera)];
  cam.resize_associations();
  const MapPointId current = cam.point_ids[static_cast<std::size_t>(keypoint)];
  if (current == old) return PointFusion::kNone;
  const MapPoint* cur = current == kNoMapPoint ? nullptr : map->point(current);
  if (cur != nullptr && !cur->bad) {
    map->replace_point(current, old);
    return PointFusion::kReplaced;
  }
  map->add_observation(old, keyframe, camera, keypoint);
  return PointFusion::kObserved;
}

LoopFusionReport fuse_loop_neighbourhoods(Map* map, const Rig& rig, const FeatureFrontend& frontend,
                                          KeyFrameId query, KeyFrameId candidate, const LoopFusionOptions& options,
                                          const std::map<KeyFrameId, SE3>& projection_poses) {
  if (map == nullptr) throw Error("fuse_loop_neighbourhoods: null map");
  LoopFusionReport report;
  std::lock_guard<std::mutex> lock(map->update_mutex());
  const KeyFrame* q = map->keyframe(query);
  const KeyFrame* c = map->keyframe(candidate);
  if (q == nullptr || q->bad || c == nullptr || c->bad) return report;

  const std::vector<KeyFrameId> old_side = side_of(*map, candidate, options);
  const std::set<KeyFrameId> old_keyframes(old_side.begin(), old_side.end());
  std::set<MapPointId> old_points;
  for (KeyFrameId id : old_side) {
    for (const KeyFrameCamera& cam : map->keyframe(id)->cameras) {
      for (MapPointId pid : cam.point_ids) {
        const MapPoint* p = pid == kNoMapPoint ? nullptr : map->point(pid);
        if (p != nullptr && !p->bad) old_points.insert(pid);
      }
    }
  }
  report.old_points = static_cast<int>(old_points.size());
  const std::vector<MapPointId> projected(old_points.begin(), old_points.end());
  ProjectionSearchOptions search = options.search;
  if (!std::isfinite(search.max_distance)) search.max_distance = frontend.distance_thresholds().strict;

  for (KeyFrameId id : side_of(*map, query, options)) {
    if (old_keyframes.count(id)) continue;
    KeyFrame* kf = map->keyframe(id);
    if (kf == nullptr || kf->bad) continue;
    ++report.current_keyframes;
    std::vector<const FeatureSet*> cameras;
    for (const KeyFrameCamera& cam : kf->cameras) cameras.push_back(&cam.features);
    std::vector<PointMatch> matches;
    const auto pose = projection_poses.find(id);
    const SE3& T_w_b = pose != projection_poses.end() ? pose->second : kf->T_w_b;
    search_by_projection(*map, rig, frontend, cameras, projected, T_w_b, search, &matches);
    for (const PointMatch& m : matches) {
      KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(m.camera)];
      cam.resize_associations();
      // No merging of two old points.
      if (old_points.count(cam.point_ids[static_cast<std::size_t>(m.keypoint)])) continue;
      const PointFusion done = take_old_point(map, id, m.camera, m.keypoint, m.point);
      if (done == PointFusion::kReplaced) ++report.fused;
      if (done == PointFusion::kObserved) ++report.observations_added;
    }
  }
  return report;
}

}  // namespace geoflow
