// Internal to the tracking module (not for other modules): the per-frame scratch that the
// tracker's pipeline stages (tracker.cpp, tracker_stages.cpp) hand to each other.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "features/feature_types.h"
#include "imu/preintegration.h"
#include "map/map_types.h"
#include "tracking/local_map.h"

namespace geoflow {

// One camera's tracks of this frame while they are being built.
struct TrackerCameraWork {
  std::vector<Eigen::Vector2f> prev_uv, fallback, seeds, predicted, flowed_uv;
  std::vector<uint8_t> guided, ok;
  std::vector<uint8_t> guide_failed;  // guided flow failed; flowed again as a 2D track
  std::vector<Keypoint> keypoints;
  std::vector<int64_t> track_ids;  // -1: a new track, id assigned after all cameras
  std::vector<MapPointId> point_ids;
  std::vector<int> prev_index;  // index in the previous frame's camera, -1 when new
  std::vector<float> prediction_error;
  std::vector<bool> inlier;
  FeatureSet detections;
  std::vector<MapPointId> visible;  // local-map points predicted inside this image
  std::vector<int64_t> reanchor;    // track ids whose anchor moves to this frame

  void add(const Keypoint& kp, int64_t track, MapPointId point, int prev, float err) {
    keypoints.push_back(kp);
    track_ids.push_back(track);
    point_ids.push_back(point);
    prev_index.push_back(prev);
    prediction_error.push_back(err);
    inlier.push_back(true);
  }
  std::size_t size() const { return keypoints.size(); }
  std::vector<Eigen::Vector2f> positions() const {
    std::vector<Eigen::Vector2f> out;
    out.reserve(keypoints.size());
    for (const Keypoint& kp : keypoints) out.push_back(kp.uv);
    return out;
  }
};

// What the prediction decided and what motion-only BA estimated, for one multi-frame.
struct TrackerFrameContext {
  bool first = false;   // no previous frame
  bool mapped = false;  // tracking against a map (kTracking or kLost)
  bool lost = false;
  bool map_changed = false;       // the reference keyframe is new or moved
  bool imu_available = false;     // IMU samples cover the last frame -> this one
  bool imu_prediction = false;    // the prediction (and the BA's IMU factor) used the IMU
  bool against_keyframe = false;  // ... from the reference keyframe's state, not the last frame's
  bool rotation_known = false;    // gyro or map tracking gives the rotation since the last frame
  NavState pred;
  ImuBias bias;  // bias the prediction used
  LocalMap local;
  NavState estimate;  // after motion-only BA (the prediction when it had no say)
  ImuBias estimate_bias;
  bool good = false;  // enough map-point inliers
};

}  // namespace geoflow
