// A 3D landmark of the map: world position, the keyframe keypoints that observe it, a
// representative descriptor and the viewing statistics used for matching and culling.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "map/map_types.h"

namespace geoflow {

struct MapPoint {
  MapPointId id = kNoMapPoint;
  Eigen::Vector3d P_w = Eigen::Vector3d::Zero();
  std::vector<PointObservation> observations;  // in the order they were added
  cv::Mat descriptor;               // 1 row: the observation descriptor with least median distance
  Eigen::Vector3d normal_w = Eigen::Vector3d::Zero();  // mean viewing direction (unit)
  double min_distance = 0.0;        // scale-invariance range of the descriptor (ORB-SLAM)
  double max_distance = 0.0;
  KeyFrameId first_keyframe = kNoKeyFrame;  // keyframe that created it
  int visible = 1;                  // frames in which it was predicted inside an image
  int found = 1;                    // frames in which it was matched/tracked
  bool bad = false;                 // culled; kept until no one refers to it

  double found_ratio() const { return visible > 0 ? static_cast<double>(found) / visible : 0.0; }
  // Whether camera `camera` of keyframe `kf` observes the point (at most one keypoint does).
  bool seen_by(KeyFrameId kf, int camera) const {
    for (const PointObservation& o : observations) {
      if (o.keyframe == kf && o.camera == camera) return true;
    }
    return false;
  }
};

}  // namespace geoflow
