#include "map/map_transfer.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"

namespace geoflow {

KeyFrameId MapIdRemap::keyframe(KeyFrameId id) const {
  const auto it = keyframes.find(id);
  return it == keyframes.end() ? kNoKeyFrame : it->second;
}

MapPointId MapIdRemap::point(MapPointId id) const {
  const auto it = points.find(id);
  return it == points.end() ? kNoMapPoint : it->second;
}

MapIdRemap move_map_contents(Map* from, Map* into) {
  if (from == nullptr || into == nullptr || from == into) throw Error("move_map_contents: two distinct maps needed");
  MapIdRemap remap;
  const std::vector<KeyFrameId> keyframes = from->keyframe_ids();
  // Keyframes first, without links (Map::add_keyframe would check them against `into`).
  bool first = true;
  for (KeyFrameId id : keyframes) {
    const KeyFrame& old = *from->keyframe(id);
    auto kf = std::make_unique<KeyFrame>(old);
    for (KeyFrameCamera& c : kf->cameras) std::fill(c.point_ids.begin(), c.point_ids.end(), kNoMapPoint);
    if (first) kf->imu_from_previous.reset();
    kf->fixed = false;
    first = false;
    remap.keyframes[id] = into->add_keyframe(std::move(kf));
  }
  // Points with their observations renamed; add_point links both directions.
  for (MapPointId id : from->point_ids()) {
    const MapPoint& old = *from->point(id);
    auto p = std::make_unique<MapPoint>(old);
    p->observations.clear();
    for (const PointObservation& o : old.observations) {
      const KeyFrameId kf = remap.keyframe(o.keyframe);
      if (kf != kNoKeyFrame) p->observations.push_back({kf, o.camera, o.keypoint});
    }
    if (p->observations.empty()) continue;
    p->first_keyframe = remap.keyframe(old.first_keyframe);
    const int visible = old.visible, found = old.found;
    const MapPointId pid = into->add_point(std::move(p));
    MapPoint* added = into->point(pid);
    added->visible = visible;
    added->found = found;
    remap.points[id] = pid;
  }
  // Empty `from`: its keyframes and points now live in `into`.
  for (KeyFrameId id : from->keyframe_ids()) {
    KeyFrame* kf = from->keyframe(id);
    kf->bad = true;
  }
  for (MapPointId id : from->point_ids()) from->erase_point(id);
  return remap;
}

}  // namespace geoflow
