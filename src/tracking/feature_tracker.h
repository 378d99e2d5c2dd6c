// One camera's feature tracking: image pyramids built once per image, pyramidal Lucas-Kanade
// flow with a forward-backward check, and masked detection of new features beside old tracks.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "camera/camera_model.h"
#include "features/feature_types.h"
#include "features/frontend.h"
#include "tracking/tracking_options.h"

namespace geoflow {

// The pyramid of one image as cv::buildOpticalFlowPyramid makes it (with derivatives), reused
// as the "next" image of one flow call and the "previous" image of the following one.
struct ImagePyramid {
  cv::Mat image;                // the 8-bit level 0 (shared, not copied)
  std::vector<cv::Mat> levels;  // OpenCV's interleaved image / derivative levels
  bool empty() const { return image.empty(); }
};

class FeatureTracker {
 public:
  // The model fixes the image size and the valid region (fisheye circle, with border_px).
  FeatureTracker(const CameraModel& model, const TrackingOptions& options);

  // Makes `gray` (CV_8UC1, the model's size) the current image and the old current one the
  // previous image. Throws Error on a wrong type or size.
  void add_image(const cv::Mat& gray);
  bool has_previous() const { return !previous_.empty(); }
  const cv::Mat& current_image() const { return current_.image; }

  // Flow of `from` (pixels in the previous image) into the current one. initial[i] is the
  // starting guess (OPTFLOW_USE_INITIAL_FLOW); pass an empty vector to start at `from`. Where
  // predicted[i] is set (empty = none) the guess is trusted to a few pixels and the flow uses
  // klt_predicted_levels first. ok[i] is true when the flow converged, came back within
  // klt_forward_backward_px from the current image (backward flow started at from[i], on
  // klt_backward_levels), and
  // ended inside the valid region. Without a previous image nothing is ok.
  void track(const std::vector<Eigen::Vector2f>& from, const std::vector<Eigen::Vector2f>& initial,
             std::vector<Eigen::Vector2f>* to, std::vector<uint8_t>* ok,
             const std::vector<uint8_t>& predicted = {}) const;

  // The detection mask of the current image: the valid region minus discs of radius
  // min_track_distance_px around `occupied`.
  cv::Mat detection_mask(const std::vector<Eigen::Vector2f>& occupied) const;
  // Runs the front-end on the current image under detection_mask(occupied).
  void detect(const FeatureFrontend& frontend, const std::vector<Eigen::Vector2f>& occupied,
              FeatureSet* out) const;

  // Valid pixels (255) of this camera: back-projectable, border_px from the invalid region.
  const cv::Mat& valid_mask() const { return valid_mask_; }
  bool is_valid(const Eigen::Vector2f& uv) const;

 private:
  // One Lucas-Kanade call from `a` into `b` for the listed points (OPTFLOW_USE_INITIAL_FLOW).
  void flow(const ImagePyramid& a, const ImagePyramid& b, const std::vector<cv::Point2f>& p0,
            std::vector<cv::Point2f>* p1, std::vector<uint8_t>* status, int levels) const;

  const CameraModel& model_;
  TrackingOptions options_;
  cv::Mat valid_mask_;
  ImagePyramid previous_;
  ImagePyramid current_;
};

// Greedy choice of up to max_count keypoints of `candidates`, strongest response first (ties to
// the lower index), each at least min_distance_px from `occupied` and from those already chosen.
// Returns indices into candidates.keypoints, in the order chosen.
std::vector<int> select_spread_keypoints(const std::vector<Keypoint>& candidates,
                                         const std::vector<Eigen::Vector2f>& occupied,
                                         double min_distance_px, int max_count, int width,
                                         int height);

}  // namespace geoflow
