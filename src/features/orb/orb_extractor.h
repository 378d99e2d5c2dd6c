// ORB keypoints and descriptors as ORB-SLAM extracts them: FAST on an image pyramid in cells
// (high threshold, then a lower one where a cell has none), quadtree spreading per level,
// intensity-centroid orientation and rotated BRIEF (256 bits).
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "features/feature_types.h"

namespace geoflow {

struct OrbOptions {
  int max_keypoints = 500;    // per image, over all levels
  float scale_factor = 1.2f;  // between consecutive pyramid levels
  int levels = 8;
  int fast_threshold = 20;     // first FAST threshold in each cell
  int min_fast_threshold = 7;  // retried in cells where the first found nothing
  int cell_size = 32;          // FAST cell side on every level, pixels
  // Budget a level could not use (too little texture, masked out) moves to the next level.
  bool carry_unused_budget = true;
};

class OrbExtractor {
 public:
  // Throws Error on options out of range.
  explicit OrbExtractor(const OrbOptions& options = OrbOptions());

  const OrbOptions& options() const { return options_; }
  // Keypoint budget of each level: a geometric series with ratio 1/scale_factor summing to
  // max_keypoints (more keypoints where the image is larger).
  const std::vector<int>& level_budgets() const { return level_budgets_; }
  // scale_factor^level.
  const std::vector<float>& level_scales() const { return level_scales_; }

  // gray: CV_8UC1; mask: empty or CV_8UC1 of the same size (keypoints where non-zero).
  // Keypoints come in full-resolution pixels, level by level; descriptors are CV_8U, 32 bytes
  // per keypoint. Deterministic and thread-safe (no state changes).
  void extract(const cv::Mat& gray, const cv::Mat& mask, std::vector<Keypoint>* keypoints,
               cv::Mat* descriptors) const;
  // Orientation and rotated BRIEF of keypoints not detected here (optical-flow tracks), on the
  // same pyramid: octaves clamped to it, scale and angle set, one descriptor row per keypoint in
  // order, none dropped.
  void describe(const cv::Mat& gray, std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const;
  // Both on one pyramid, each level blurred once: the same keypoints and descriptors as
  // extract() and describe() called one after the other.
  void extract_and_describe(const cv::Mat& gray, const cv::Mat& mask, std::vector<Keypoint>* keypoints,
                            cv::Mat* descriptors, std::vector<Keypoint>* given, cv::Mat* given_descriptors) const;

  // Distance from the edge of every pyramid level within which no keypoint is detected: the
  // orientation patch (radius 15) must lie inside the real image.
  static constexpr int kEdge = 16;
  // Half of the orientation patch (a disc of radius 15, as the 31-pixel ORB patch).
  static constexpr int kHalfPatch = 15;

 private:
  // Detection when keypoints is given, description of `given` when it is.
  void run(const cv::Mat& gray, const cv::Mat& mask, std::vector<Keypoint>* keypoints, cv::Mat* descriptors,
           std::vector<Keypoint>* given, cv::Mat* given_descriptors) const;
  // One OpenCV ORB compute on a padded level for detected (class_id = index) and given
  // (class_id = -1 - index) keypoints: given rows into given_descriptors, detected rows in order
  // of detected_order (class ids) into detected_descriptors.
  void describe_level(const cv::Mat& padded, const std::vector<cv::KeyPoint>& given,
                      const std::vector<cv::KeyPoint>& detected, std::vector<int>* detected_order,
                      cv::Mat* given_descriptors, cv::Mat* detected_descriptors = nullptr) const;

  OrbOptions options_;
  std::vector<int> level_budgets_;
  std::vector<float> level_scales_;
};

// Intensity-centroid orientation in degrees [0, 360) of the disc of radius OrbExtractor::
// kHalfPatch around pixel (x, y) of `image`; the disc must lie inside the image.
float intensity_centroid_angle(const cv::Mat& image, int x, int y);

}  // namespace geoflow
