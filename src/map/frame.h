// A tracked multi-camera frame between keyframes: per camera the tracked feature positions with
// their track ids and map-point links, and the body state estimate. Keyframes are made from it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "features/feature_types.h"
#include "geometry/se3.h"
#include "imu/preintegration.h"
#include "map/map_types.h"

namespace geoflow {

// Features of one camera in one frame. All vectors have keypoints.size() entries.
struct FrameCamera {
  std::vector<Keypoint> keypoints;      // current pixel positions (tracked or newly detected)
  std::vector<int64_t> track_ids;       // feature-track id, unique over the run and cameras
  std::vector<MapPointId> point_ids;    // map point tracked by this keypoint, or kNoMapPoint
  std::vector<bool> inlier;             // survived the geometric checks and motion-only BA
  std::vector<float> depth;             // RGB-D depth at the keypoint, metres (0 = none)
  // Optional descriptors, one row per keypoint (e.g. from extract() for fresh detections); when
  // empty the keyframe builder describes the keypoints on `image`.
  cv::Mat descriptors;
  cv::Mat image;                        // the camera's 8-bit image (shared, not copied)
  cv::Mat depth_image;                  // CV_32F metres, empty without depth
  // Rotation of this camera from the image's time to the depth image's (p_depth = R p_image):
  // the two are taken up to ~17 ms apart, and during a fast turn that moves the depth image by
  // pixels; the depth of a keypoint is read where its ray was at the depth image's time.
  Eigen::Matrix3d R_depth_image = Eigen::Matrix3d::Identity();
  std::size_t size() const { return keypoints.size(); }
};

struct Frame {
  std::size_t index = 0;                // multi-frame index in the run
  int64_t t_ns = 0;
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  ImuBias bias;
  std::vector<FrameCamera> cameras;
  // Pre-integration from the last keyframe to this frame (for the keyframe's IMU edge).
  std::optional<PreintegratedImu> imu_from_keyframe;
  KeyFrameId reference_keyframe = kNoKeyFrame;
};

}  // namespace geoflow
