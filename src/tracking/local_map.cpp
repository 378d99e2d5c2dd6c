#include "tracking/local_map.h"

#include <algorithm>

namespace geoflow {

void LocalMap::add(const MapPoint& point) {
  if (index_.count(point.id) != 0) return;
  LocalMapPoint p;
  p.id = point.id;
  p.P_w = point.P_w;
  p.descriptor = point.descriptor;
  p.normal_w = point.normal_w;
  p.min_distance = point.min_distance;
  p.max_distance = point.max_distance;
  index_.emplace(p.id, points_.size());
  points_.push_back(std::move(p));
}

const LocalMapPoint* LocalMap::find(MapPointId id) const {
  const auto it = index_.find(id);
  return it == index_.end() ? nullptr : &points_[it->second];
}

LocalMap snapshot_local_map(const Map& map, KeyFrameId reference, int num_keyframes,
                            const std::vector<MapPointId>& extra) {
  LocalMap local;
  if (reference != kNoKeyFrame && map.keyframe(reference) != nullptr) {
    for (MapPointId id : map.points_seen_by(map.local_keyframes(reference, num_keyframes))) {
      const MapPoint* p = map.point(id);
      if (p != nullptr && !p->bad) local.add(*p);
    }
  }
  std::vector<MapPointId> sorted = extra;
  std::sort(sorted.begin(), sorted.end());
  for (MapPointId id : sorted) {
    if (id == kNoMapPoint) continue;
    const MapPoint* p = map.point(id);
    if (p != nullptr && !p->bad) local.add(*p);
  }
  return local;
}

}  // namespace geoflow
