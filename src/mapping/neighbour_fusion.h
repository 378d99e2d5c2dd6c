// Duplicate map points fused between a new keyframe and its covisible neighbours (ORB-SLAM's
// SearchInNeighbors on a rig): the same surface point triangulated twice becomes one point.
#pragma once

#include "camera/rig.h"
#include "features/frontend.h"
#include "map/map.h"
#include "map/projection_search.h"

namespace geoflow {

struct NeighbourFusionOptions {
  bool enabled = true;
  // Targets: the keyframe's best covisible keyframes, and of each its own best (ORB-SLAM2: 10
  // and 5). Without the second level (deterministic, 6-DoF / 7-DoF ATE): TUM fr1/rpy 2.07 / 1.85
  // cm against 2.04 / 1.83 with it, KITTI piece 1.38 / 0.29 m against 1.40 / 0.30, room-rig3-
  // fisheye 60 s 0.26 / 0.22 cm against 0.43 / 0.15 and its first 20 s 0.32 against 0.50 cm.
  int first_level = 10;
  int second_level = 0;
  // ORB-SLAM fuses within 3 px (x the level's scale) of the projection at its strict descriptor
  // threshold; the ratio test keeps a repeated texture from tying two surfaces together. An
  // infinite max_distance means the front-end's strict threshold.
  ProjectionSearchOptions search = [] {
    ProjectionSearchOptions s;
    s.radius_px = 3.0;
    s.ratio = 0.8;
    return s;
  }();
};

struct NeighbourFusionReport {
  int targets = 0;             // neighbour keyframes searched
  int fused = 0;               // point pairs made one (Map::replace_point)
  int observations_added = 0;  // keypoints without a point that took a neighbour's
};

// Projects the keyframe's points into every target keyframe and the targets' points into the
// keyframe; a match whose keypoint already has another point fuses the two (the one with more
// observations survives, as in ORB-SLAM), one without a point becomes an observation. A point
// is never matched in a keyframe camera that already sees it. Call under map->update_mutex().
NeighbourFusionReport fuse_with_neighbours(Map* map, const Rig& rig, const FeatureFrontend& frontend, KeyFrameId id,
                                           const NeighbourFusionOptions& options);

}  // namespace geoflow
