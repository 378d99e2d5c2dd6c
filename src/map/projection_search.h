// Search by projection (ORB-SLAM's SearchByProjection on a rig): map points projected with a
// body pose into every camera and matched to the frame's keypoints in windows around them.
#pragma once

#include <limits>
#include <vector>

#include "camera/rig.h"
#include "features/frontend.h"
#include "geometry/se3.h"
#include "map/map.h"

namespace geoflow {

// Keypoint `keypoint` of camera `camera` of a frame matched to map point `point`.
struct PointMatch {
  int camera = 0;
  int keypoint = 0;
  MapPointId point = kNoMapPoint;
};

// ORB-SLAM's scale prediction: the pyramid level at which `point` should appear at `range`
// metres in features of `frame`'s pyramid; `window` is restricted to that level +- 1. No change
// without a distance range or a single-level pyramid.
void restrict_to_predicted_octaves(const MapPoint& point, double range, const FeatureSet& frame,
                                   WindowQuery* window);

struct ProjectionSearchOptions {
  double radius_px = 8.0;           // window radius around each projection
  double max_view_angle_rad = 1.0;  // from the point's mean viewing direction
  double ratio = 0.9;               // best / second best inside a window
  double max_distance = std::numeric_limits<double>::infinity();  // descriptor distance
};

// Projects the good points of `points` (with a descriptor, seen within max_view_angle_rad of
// their normal and inside 0.8..1.2 of their distance range) with T_w_b into every camera of
// `cameras` (one per rig camera; empty ones skipped) and matches them in windows on the
// predicted pyramid level +- 1. A keypoint or point already in *matches for that camera is not
// matched again. Appends the new matches and returns how many.
int search_by_projection(const Map& map, const Rig& rig, const FeatureFrontend& frontend,
                         const std::vector<const FeatureSet*>& cameras, const std::vector<MapPointId>& points,
                         const SE3& T_w_b, const ProjectionSearchOptions& options, std::vector<PointMatch>* matches);

}  // namespace geoflow
