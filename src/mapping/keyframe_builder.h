// Makes a KeyFrame from a tracked Frame: the tracked keypoints with descriptors (described on the
// image when the tracker has none), fresh detections in the gaps, track ids, map points, depth.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "camera/rig.h"
#include "depth/depth_sampling.h"
#include "features/frontend.h"
#include "map/frame.h"
#include "map/keyframe.h"
#include "map/map.h"

namespace geoflow {

struct KeyFrameBuilderOptions {
  // Detect new features (front-end extract()) where no tracked keypoint is, so keyframes carry
  // a full feature set for cross-camera matching and place recognition.
  bool detect_new_features = true;
  // A fresh detection closer than this to a tracked keypoint is not added (pixels).
  int new_feature_min_distance_px = 10;
  // Keep fresh detections this far inside a camera's valid region (fisheye image circle).
  int valid_mask_border_px = 4;
  // Pyramid of the front-end, written into the FeatureSet when no detection run reports it.
  int pyramid_levels = 8;
  float scale_factor = 1.2f;
  // Depth of the fresh detections (the tracker's keypoints come with theirs).
  DepthValidity depth_validity;
};

class KeyFrameBuilder {
 public:
  // frontend may be nullptr: then keyframes carry the frame's descriptors only (or none).
  // Throws Error for a null rig.
  KeyFrameBuilder(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                  const KeyFrameBuilderOptions& options = KeyFrameBuilderOptions());

  // The keyframe for `frame` (id unset): per camera, the frame's keypoints in order (index i of
  // the frame is index i of the keyframe) with their track ids and depth; map points of
  // inlier keypoints (outliers lose theirs); then fresh detections (track id -1, no point,
  // depth sampled from the depth image). Descriptors: the frame's when it has one row per
  // keypoint, else described on the image; empty (0 rows) when neither is possible. The
  // pre-integration from the last keyframe becomes imu_from_previous. Throws Error when the
  // frame's camera count differs from the rig's or its per-keypoint vectors disagree in size.
  std::unique_ptr<KeyFrame> build(const Frame& frame) const;

  // build() and Map::add_keyframe (which links the map points both ways). Caller holds the
  // map's update mutex when other threads use the map.
  KeyFrameId insert(const Frame& frame, Map* map) const;

  const KeyFrameBuilderOptions& options() const { return options_; }

 private:
  KeyFrameCamera build_camera(const FrameCamera& in, std::size_t camera) const;
  const cv::Mat& valid_mask(std::size_t camera) const;  // made on first use

  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend* frontend_;
  KeyFrameBuilderOptions options_;
  mutable std::mutex masks_mutex_;
  mutable std::vector<cv::Mat> valid_masks_;  // per camera, empty until first needed
};

}  // namespace geoflow
