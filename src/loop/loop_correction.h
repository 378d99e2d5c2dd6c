// Loop correction (ORB-SLAM3 style): the verified pose of the query keyframe corrects its
// covisible neighbourhood, a 4-DoF (visual-inertial), 6-DoF or 7-DoF Sim(3) (monocular) pose
// graph spreads it over the whole map, points and velocities follow, and duplicate points fuse.
#pragma once

#include <map>

#include <cstdint>
#include <vector>

#include "backend/pose_graph.h"
#include "geometry/se3.h"
#include "loop/loop_verifier.h"
#include "map/map.h"

namespace geoflow {

struct LoopCorrectionOptions {
  // 4-DoF (x, y, z, yaw: gravity fixes roll and pitch of a visual-inertial map) or 6-DoF.
  bool four_dof = true;
  // 7-DoF Sim(3) graph with the loop's scale (LoopConstraint::scale), for maps whose scale is
  // not observable (monocular, visual-only); overrides four_dof. Each keyframe then gets a
  // scale too: the points it made move with it and scale about it.
  bool seven_dof = false;
  // The query's neighbourhood, corrected directly: keyframes sharing this many points with it.
  int neighbourhood_min_shared = 15;
  // Odometry edges: consecutive keyframes (the previous/next chain) and keyframe pairs sharing
  // at least this many points (ORB-SLAM's essential graph: 100).
  int covisibility_edge_min_shared = 100;
  // Information of odometry and loop edges (ORB-SLAM uses identity for both).
  double odometry_weight = 1.0;
  double loop_weight = 1.0;
  PoseGraphOptions pose_graph;
};

// What the verifier established: the query keyframe's pose in the map (T_w_b of the
// verification, which puts it next to the candidate) and its matches with old map points.
struct LoopConstraint {
  KeyFrameId query = kNoKeyFrame;
  KeyFrameId candidate = kNoKeyFrame;
  SE3 T_w_query;                   // the corrected pose of the query
  // Sim(3) loops (verify_keyframe_sim3): distances around the query grow by this factor (its
  // map scale relative to the candidate's); used by seven_dof only.
  double scale = 1.0;
  std::vector<PointMatch> matches;  // query keypoint (camera, keypoint) <-> old map point
};

struct LoopCorrectionReport {
  bool applied = false;
  int keyframes = 0;             // nodes of the pose graph
  int odometry_edges = 0;
  int loop_edges = 0;
  int neighbourhood = 0;         // keyframes corrected directly (the query included)
  int points_moved = 0;
  int points_fused = 0;          // query points replaced by old ones (Map::replace_point)
  int observations_added = 0;    // query keypoints without a point that got the old one
  double query_correction_m = 0.0;  // translation of the query's correction
  double min_scale = 1.0;           // seven_dof: the smallest and largest keyframe scale applied
  double max_scale = 1.0;
  double max_keyframe_shift_m = 0.0;
  // The neighbourhood's poses moved by the loop's correction alone, before the graph spread the
  // residual: consistent with the verification, so what fusion projects the old points with.
  std::map<KeyFrameId, SE3> directly_corrected;
  PoseGraphReport pose_graph;
  double seconds = 0.0;
};

// Applies a verified loop to the map. Takes map->update_mutex() itself (for reading the
// graph and again for writing the result; the pose graph is solved without it). The first
// keyframe of the map and keyframes marked fixed stay where they are together with the
// candidate. Returns applied = false (map untouched) when the query or candidate is unknown
// or bad. Throws Error when a match names a keypoint out of range.
LoopCorrectionReport correct_loop(Map* map, const LoopConstraint& loop,
                                  const LoopCorrectionOptions& options = LoopCorrectionOptions());

}  // namespace geoflow
