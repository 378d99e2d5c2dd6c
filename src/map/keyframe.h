// A keyframe: the body state at one multi-frame, every camera's features with their map-point
// associations, the IMU pre-integration from the previous keyframe, and the global descriptor.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "features/feature_types.h"
#include "geometry/se3.h"
#include "imu/preintegration.h"
#include "map/map_types.h"

namespace geoflow {

// One camera of a keyframe. features.keypoints[i] is associated with map point
// point_ids[i] (kNoMapPoint when none) and, for RGB-D, has depth[i] metres (0 = none).
// track_ids[i] is the tracker's feature-track id (-1 when none), kept for triangulation.
struct KeyFrameCamera {
  FeatureSet features;
  std::vector<MapPointId> point_ids;
  std::vector<float> depth;
  std::vector<int64_t> track_ids;

  std::size_t size() const { return features.keypoints.size(); }
  // Resizes the side arrays to features.size() (kNoMapPoint / 0 / -1 for new entries).
  void resize_associations();
};

struct KeyFrame {
  KeyFrameId id = kNoKeyFrame;
  int64_t t_ns = 0;
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  ImuBias bias;
  std::vector<KeyFrameCamera> cameras;  // one per rig camera
  // Pre-integration from the previous keyframe (in time) to this one; empty for the first
  // keyframe and without an IMU.
  std::optional<PreintegratedImu> imu_from_previous;
  KeyFrameId previous = kNoKeyFrame;
  KeyFrameId next = kNoKeyFrame;
  GlobalDescriptor unified_descriptor;  // A({v_k}) for place recognition (filled by loop module)
  bool fixed = false;                   // held constant by every optimisation (map origin)
  bool bad = false;                     // culled
  // Set when culled: the keyframe before it then and the pose relative to it, so that frames
  // tracked against this keyframe can still follow the map (Map::followed_pose).
  KeyFrameId culled_parent = kNoKeyFrame;
  SE3 T_parent_b;

  std::size_t num_cameras() const { return cameras.size(); }
  // Number of keypoints with a map point, over all cameras (bad points included).
  int num_associated() const;
};

}  // namespace geoflow
