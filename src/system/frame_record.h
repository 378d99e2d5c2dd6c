// The pose record of every processed frame, kept relative to its reference keyframe so that
// later refinement of the keyframes (local BA, IMU initialisation) carries the frame along.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/se3.h"
#include "io/trajectory.h"
#include "map/map.h"
#include "mapping/local_mapper.h"

namespace geoflow {

struct FrameRecord {
  std::size_t index = 0;
  int64_t t_ns = 0;
  bool has_pose = false;
  bool coasted = false;                    // the pose is a guess (coasting while lost), not tracked
  std::size_t map_index = 0;
  SE3 T_w_b;                               // as tracked, in the map's world frame
  KeyFrameId reference = kNoKeyFrame;      // the keyframe it was tracked against
  SE3 T_ref_b;                             // pose relative to that keyframe at tracking time
  std::size_t imu_generation = 0;          // IMU initialisations of its map before it was tracked
  uint64_t world_revision = 0;             // its map's Map::world_revision() when it was tracked
  bool keyframe = false;                   // made into a keyframe
};

// Everything refine_frame_poses needs of one map.
struct MapFrameOfReference {
  const Map* map = nullptr;
  std::vector<ImuInitializationEvent> imu_events;  // oldest first
  // Where the map sits in the output frame: fixed (T_out_w; the first map) or tied to the
  // output trajectory, the first pose of record `tie_record` being `tie_pose` in the output
  // frame (a map started after a loss continues the trajectory). The tie is re-derived from
  // that record's final pose, so it follows the map through its IMU initialisations.
  SE3 T_out_w;
  bool tied = false;
  std::size_t tie_record = 0;  // index into the records
  SE3 tie_pose;
};

// Final body poses of `records` (those with a pose). A frame follows its reference keyframe
// (T_w_kf_now * T_ref_b, the relative translation measured at camera 0 and scaled by every IMU
// initialisation after the frame), where a culled keyframe stands where it follows its parent
// (Map::followed_pose); when the keyframe is unknown it takes the
// correction (final pose * carried tracked pose^-1) of the nearest frame of the same map and
// world revision that had one, earlier first, then later (a loop correction between two frames
// puts their tracked poses in different frames), else of the nearest earlier frame of the map;
// applied to its tracked pose carried through the later IMU initialisations. Then each map's
// output transform applies.
// Takes each map's update mutex.
Trajectory refine_frame_poses(const std::vector<FrameRecord>& records, const std::vector<MapFrameOfReference>& maps,
                              const SE3& T_b_c0);

}  // namespace geoflow
