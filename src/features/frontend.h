// The abstract feature front-end: extraction per camera image plus the descriptor distance and
// matchers that go with its descriptors. Downstream code holds a FeatureFrontend and never asks
// which implementation (ORB, learned) it is.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "features/feature_types.h"
#include "features/keypoint_grid.h"

namespace geoflow {

// Descriptor distances a front-end considers a confident (strict) and an acceptable (loose)
// match, in its own units: ORB-SLAM's 50 and 100 bits for ORB.
struct DistanceThresholds {
  double strict = 0.0;
  double loose = 0.0;
};

class FeatureFrontend {
 public:
  virtual ~FeatureFrontend() = default;

  // Short name for logs and configs, e.g. "orb".
  virtual std::string name() const = 0;
  virtual DescriptorKind descriptor_kind() const = 0;
  virtual DistanceThresholds distance_thresholds() const = 0;
  // The most keypoints extract() returns for one image.
  virtual int max_keypoints() const = 0;

  // Detects keypoints and describes them. gray: CV_8UC1. mask: empty (whole image valid) or
  // CV_8UC1 of the same size, keypoints only where it is non-zero. Replaces *out (its global
  // descriptor is left empty). Deterministic, and const so one front-end may serve several
  // cameras from several threads. Throws Error on a wrong image type or mask size.
  virtual void extract(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out) const = 0;

  // Describes given keypoints (e.g. tracked by optical flow, so never detected here) of gray
  // (CV_8UC1): sets each keypoint's orientation and writes one descriptor row per keypoint, in
  // order, none dropped. Keypoints keep their octave (clamped to the pyramid). The base class
  // throws Error: a front-end that cannot describe arbitrary keypoints says so.
  virtual void describe(const cv::Mat& gray, std::vector<Keypoint>* keypoints,
                        cv::Mat* descriptors) const;

  // extract(gray, mask, out) and describe(gray, keypoints, descriptors) at once: a front-end that
  // shares its pyramid between the two does both for little more than one. The default calls
  // the two in turn.
  virtual void extract_and_describe(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out,
                                    std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const;

  // Distance between two rows of this front-end's descriptors.
  virtual double descriptor_distance(const cv::Mat& a_row, const cv::Mat& b_row) const;

  // Matches a (query) against b (train); see MatchOptions.
  virtual std::vector<Match> match(const FeatureSet& a, const FeatureSet& b,
                                   const MatchOptions& options) const;

  // Guided search around predicted pixels (search by projection); see match_in_windows in
  // matcher.h. `grid` may be nullptr or a KeypointGrid over train.keypoints.
  virtual std::vector<Match> match_in_windows(const cv::Mat& query_descriptors,
                                              const std::vector<WindowQuery>& windows,
                                              const FeatureSet& train,
                                              const WindowMatchOptions& options,
                                              const KeypointGrid* grid = nullptr) const;

 protected:
  // Throws Error unless gray is a non-empty CV_8UC1 image and mask is empty or a CV_8UC1
  // image of the same size.
  static void check_extract_inputs(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out);
};

}  // namespace geoflow
