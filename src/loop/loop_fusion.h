// Map-point fusion across a corrected loop (ORB-SLAM's SearchAndFuse on a rig): the old side's
// points are projected into every keyframe of the query's neighbourhood and take over its points.
#pragma once

#include <map>

#include "camera/rig.h"
#include "features/frontend.h"
#include "map/projection_search.h"
#include "map/map.h"

namespace geoflow {

struct LoopFusionOptions {
  // Both neighbourhoods: the keyframe and those sharing at least this many points with it.
  int neighbourhood_min_shared = 15;
  // At most this many keyframes per side, the most connected first (0 = all).
  int max_keyframes_per_side = 20;
  // Tighter than the verifier's guided matching (8 px, ratio 0.9, loose threshold): a wrong fusion
  // ties two places together for good. ORB-SLAM fuses within 3-4 px at its strict threshold (50
  // bits for ORB). An infinite max_distance means the front-end's strict threshold.
  ProjectionSearchOptions search = [] {
    ProjectionSearchOptions s;
    s.radius_px = 4.0;
    s.ratio = 0.8;
    return s;
  }();
};

// What take_old_point did.
enum class PointFusion { kNone, kReplaced, kObserved };

// Keypoint (camera, keypoint) of keyframe `keyframe` takes the old point: a good point it has
// already is replaced into the old one (Map::replace_point: kReplaced), a keypoint without one
// becomes an observation of it (kObserved); nothing happens when the old point is gone or bad or
// the keypoint has it already. Call under map->update_mutex().
PointFusion take_old_point(Map* map, KeyFrameId keyframe, int camera, int keypoint, MapPointId old);

struct LoopFusionReport {
  int current_keyframes = 0;  // keyframes of the query's side searched
  int old_points = 0;         // points of the candidate's side projected
  int fused = 0;              // current points replaced by an old one
  int observations_added = 0; // keypoints without a point that took an old one
};

// Call under no lock (takes map->update_mutex()), after correct_loop moved the query's side into
// the candidate's frame. Keyframes on both sides are kept apart: one seen from both is old side.
// A keypoint whose point is already an old-side point is left alone (no merging of old points).
// projection_poses: where given, the pose a current keyframe is projected with instead of its
// T_w_b (LoopCorrectionReport::directly_corrected: after the graph spread the loop's residual,
// a revisit keyframe can be off by more than the search window).
LoopFusionReport fuse_loop_neighbourhoods(Map* map, const Rig& rig, const FeatureFrontend& frontend,
                                          KeyFrameId query, KeyFrameId candidate,
                                          const LoopFusionOptions& options = LoopFusionOptions(),
                                          const std::map<KeyFrameId, SE3>& projection_poses = {});

}  // namespace geoflow
