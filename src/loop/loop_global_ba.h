// Global bundle adjustment of a whole map after a loop correction: every good keyframe and point,
// the IMU chain when the map is visual-inertial; solved without the map lock, written back.
#pragma once

#include <functional>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "map/map.h"

namespace geoflow {

struct MapGlobalBaReport {
  BaReport ba;
  int removed_observations = 0;  // BA outliers unlinked from the map
  int propagated_keyframes = 0;  // made while it solved: moved with their predecessor
  int propagated_points = 0;     // made while it solved: moved with their first keyframe
  double seconds = 0.0;
};

// Runs a write-back (e.g. with local mapping paused: MappingLink::run_exclusive).
using WriteBackGuard = std::function<void(const std::function<void()>&)>;

// The same problem LocalMapper builds for its full VI-BA after IMU initialisation (all keyframes
// free except fixed ones, every point they see, IMU edges between consecutive keyframes when
// with_imu), but usable from loop closing; LocalMapper::run_ba is private. Takes
// map->update_mutex() to read and to write back; keyframes and points culled meanwhile are
// skipped. Velocities and biases are written only with_imu. Keyframes and points added while
// it solved (local mapping running beside it) are not in the problem: at write-back each such
// keyframe takes the correction (new pose * old pose^-1) of its nearest predecessor that was
// optimised, and each such point that of its first keyframe, so the map stays consistent (as
// ORB-SLAM3 propagates its global BA through the spanning tree). `guard`, when given, runs the
// write-back (so it can pause local mapping around it); otherwise it runs directly.
MapGlobalBaReport global_bundle_adjust_map(Map* map, const Rig& rig, bool with_imu, const BaOptions& options,
                                           const WriteBackGuard& guard = WriteBackGuard());

// The same BA over a window of the map only (the welded area of a loop on a map too large for a
// global BA): the good keyframes of `window` free, every point they see, and the other
// keyframes that see those points fixed (at most max_fixed_keyframes: Map::observers_outside,
// local BA's rule); IMU edges where both ends are in the problem. Keyframes
// and points made while it solved move with their predecessor / first keyframe as above;
// nothing else outside the problem moves. An empty window does nothing.
MapGlobalBaReport bundle_adjust_map_window(Map* map, const Rig& rig, bool with_imu, const BaOptions& options,
                                           const std::vector<KeyFrameId>& window, int max_fixed_keyframes,
                                           const WriteBackGuard& guard = WriteBackGuard());

}  // namespace geoflow
