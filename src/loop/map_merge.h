// Map merging (multi-session maps): a keyframe of a newer map verified against an older map
// moves the newer map into the older one's frame, then loop correction fuses the seam.
#pragma once

#include <string>
#include <vector>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "geometry/se3.h"
#include "loop/loop_correction.h"
#include "loop/loop_global_ba.h"
#include "map/projection_search.h"
#include "map/map.h"
#include "map/map_transfer.h"

namespace geoflow {

struct MapMergeOptions {
  // Both maps gravity-aligned (visual-inertial): the correction between their frames may only
  // turn about gravity; a verified pose implying more tilt than max_tilt_rad is refused, and
  // the tilt within it is dropped (yaw + translation are applied).
  bool inertial = true;
  double max_tilt_rad = 3.0 * 3.14159265358979323846 / 180.0;
  LoopCorrectionOptions correction;  // the seam: pose graph and point fusion (four_dof = inertial)
  bool global_ba = true;             // then a global BA over the merged map
  BaOptions global_ba_options;
};

// The transform from the newer map's frame into the older one that the verified pose of a
// query keyframe implies: T_old_query * T_new_query^-1, tilt removed when `inertial`.
// Returns false (with the tilt) when inertial and the tilt exceeds max_tilt_rad.
bool merge_transform(const SE3& T_old_query, const SE3& T_new_query, const MapMergeOptions& options, SE3* T_old_new,
                     double* tilt_rad);

struct MapMergeReport {
  bool merged = false;
  std::string reason;         // why not (empty when merged)
  SE3 T_into_from;            // applied to the newer map before it moved
  double tilt_rad = 0.0;      // of the verified correction (dropped when inertial)
  int keyframes_moved = 0;
  int points_moved = 0;
  MapIdRemap ids;             // newer map's ids -> ids in the merged map
  LoopCorrectionReport seam;  // the loop correction at the seam
  MapGlobalBaReport global_ba;
  double seconds = 0.0;
};

// Merges `from` into `into`: keyframe `query` of `from` was verified against keyframe
// `candidate` of `into` at body pose T_into_query with `matches` (query keypoints <-> points of
// `into`). `from` is moved by merge_transform, its keyframes and points join `into`
// (move_map_contents; `from` is left empty), the loop correction fuses the matched points and
// spreads the remaining correction, and a global BA runs (options). Takes the maps' update
// mutexes itself; nothing else may change either map meanwhile (stop their mappers first).
MapMergeReport merge_maps(Map* into, Map* from, KeyFrameId query, KeyFrameId candidate, const SE3& T_into_query,
                          const std::vector<PointMatch>& matches, const Rig& rig, const MapMergeOptions& options);

}  // namespace geoflow
