// Moving the contents of one map into another (map merging): every good keyframe and point
// gets a fresh id in the receiving map, links and the time chain are rebuilt there.
#pragma once

#include <map>

#include "map/map.h"

namespace geoflow {

// Old id (in the map moved from) -> new id (in the receiving map).
struct MapIdRemap {
  std::map<KeyFrameId, KeyFrameId> keyframes;
  std::map<MapPointId, MapPointId> points;
  KeyFrameId keyframe(KeyFrameId id) const;  // kNoKeyFrame when not moved
  MapPointId point(MapPointId id) const;     // kNoMapPoint when not moved
};

// Moves the good keyframes (id order, appended after `into`'s newest: a second session's clock
// may even be behind the first's) and good points of `from` into `into`, with their poses as
// they are, observations, descriptors, IMU pre-integrations (the first moved keyframe keeps
// none: nothing measured the gap) and viewing statistics. Keyframes lose their `fixed` mark.
// `from` is left empty. The caller holds both maps' update mutexes. Error when from == into.
MapIdRemap move_map_contents(Map* from, Map* into);

}  // namespace geoflow
