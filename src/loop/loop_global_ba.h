// Global bundle adjustment of a whole map after a loop correction: every good keyframe and point,
// the IMU chain when the map is visual-inertial; solved without the map lock, written back.
#pragma once

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "map/map.h"

namespace geoflow {

struct MapGlobalBaReport {
  BaReport ba;
  int removed_observations = 0;  // BA outliers unlinked from the map
  double seconds = 0.0;
};

// The same problem LocalMapper builds for its full VI-BA after IMU initialisation (all keyframes
// free except fixed ones, every point they see, IMU edges between consecutive keyframes when
// with_imu), but usable from loop closing; LocalMapper::run_ba is private. Takes
// map->update_mutex() to read and to write back; keyframes and points culled meanwhile are
// skipped. Velocities and biases are written only with_imu.
MapGlobalBaReport global_bundle_adjust_map(Map* map, const Rig& rig, bool with_imu, const BaOptions& options);

}  // namespace geoflow
