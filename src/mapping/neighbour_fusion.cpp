#include "mapping/neighbour_fusion.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"

namespace geoflow {
namespace {

std::vector<KeyFrameId> fusion_targets(const Map& map, KeyFrameId id, const NeighbourFusionOptions& o) {
  std::vector<KeyFrameId> targets;
  auto add = [&](KeyFrameId k) {
    const KeyFrame* kf = map.keyframe(k);
    if (k == id || kf == nullptr || kf->bad) return;
    if (std::find(targets.begin(), targets.end(), k) == targets.end()) targets.push_back(k);
  };
  std::vector<KeyFrameId> first;
  for (const auto& [k, shared] : map.covisible_keyframes(id)) {
    (void)shared;
    if (static_cast<int>(first.size()) >= o.first_level) break;
    first.push_back(k);
    add(k);
  }
  for (KeyFrameId k : first) {
    int taken = 0;
    for (const auto& [second, shared] : map.covisible_keyframes(k)) {
      (void)shared;
      if (taken >= o.second_level) break;
      if (second == id) continue;
      add(second);
      ++taken;
    }
  }
  return targets;
}

// `points` projected into keyframe `target`, camera by camera, and fused where they match.
void fuse_into(Map* map, const Rig& rig, const FeatureFrontend& frontend, KeyFrameId target,
               const std::vector<MapPointId>& points, const ProjectionSearchOptions& search,
               NeighbourFusionReport* report) {
  KeyFrame* kf = map->keyframe(target);
  if (kf == nullptr || kf->bad) return;
  const FeatureSet none;
  for (std::size_t k = 0; k < kf->cameras.size(); ++k) {
    KeyFrameCamera& cam = kf->cameras[k];
    if (cam.features.empty()) continue;
    cam.resize_associations();
    const int camera = static_cast<int>(k);
    std::vector<MapPointId> candidates;
    for (MapPointId pid : points) {
      const MapPoint* p = map->point(pid);
      if (p != nullptr && !p->bad && !p->seen_by(target, camera)) candidates.push_back(pid);
    }
    if (candidates.empty()) continue;
    std::vector<const FeatureSet*> cameras(kf->cameras.size(), &none);
    cameras[k] = &cam.features;
    std::vector<PointMatch> matches;
    search_by_projection(*map, rig, frontend, cameras, candidates, kf->T_w_b, search, &matches);
    for (const PointMatch& m : matches) {
      // Earlier fusions of this pass can have merged the point away or into this camera.
      const MapPoint* incoming = map->point(m.point);
      if (incoming == nullptr || incoming->bad || incoming->seen_by(target, camera)) continue;
      const MapPointId present = cam.point_ids[static_cast<std::size_t>(m.keypoint)];
      const MapPoint* existing = present == kNoMapPoint ? nullptr : map->point(present);
      if (existing == nullptr || existing->bad) {
        map->add_observation(m.point, target, camera, m.keypoint);
        ++report->observations_added;
        continue;
      }
      if (existing->observations.size() >= incoming->observations.size()) {
        map->replace_point(m.point, present);
      } else {
        map->replace_point(present, m.point);
      }
      ++report->fused;
    }
  }
}

}  // namespace

NeighbourFusionReport fuse_with_neighbours(Map* map, const Rig& rig, const FeatureFrontend& frontend, KeyFrameId id,
                                           const NeighbourFusionOptions& options) {
  if (map == nullptr) throw Error("fuse_with_neighbours: null map");
  if (options.first_level < 0 || options.second_level < 0) {
    throw Error("fuse_with_neighbours: first_level and second_level must be >= 0");
  }
  NeighbourFusionReport report;
  const KeyFrame* kf = map->keyframe(id);
  if (!options.enabled || kf == nullptr || kf->bad) return report;
  const std::vector<KeyFrameId> targets = fusion_targets(*map, id, options);
  report.targets = static_cast<int>(targets.size());
  if (targets.empty()) return report;
  ProjectionSearchOptions search = options.search;
  if (!std::isfinite(search.max_distance)) search.max_distance = frontend.distance_thresholds().strict;

  // The keyframe's points read again for each target: one fused into a target's point is that
  // point now, which the next target may see too.
  for (KeyFrameId t : targets) fuse_into(map, rig, frontend, t, map->points_seen_by({id}), search, &report);
  // The targets' points (fusions above included) into the keyframe.
  const std::vector<MapPointId> theirs = map->points_seen_by(targets);
  fuse_into(map, rig, frontend, id, theirs, search, &report);
  return report;
}

}  // namespace geoflow
