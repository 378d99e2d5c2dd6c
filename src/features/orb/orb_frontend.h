// The ORB front-end: OrbExtractor behind the FeatureFrontend interface, with Hamming distance
// and ORB-SLAM's match thresholds (50 / 100 bits).
#pragma once

#include <string>

#include "features/frontend.h"
#include "features/orb/orb_extractor.h"

namespace geoflow {

class OrbFrontend : public FeatureFrontend {
 public:
  explicit OrbFrontend(const OrbOptions& options = OrbOptions());

  std::string name() const override { return "orb"; }
  DescriptorKind descriptor_kind() const override { return DescriptorKind::kBinary256; }
  DistanceThresholds distance_thresholds() const override { return {50.0, 100.0}; }
  int max_keypoints() const override { return extractor_.options().max_keypoints; }

  void extract(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out) const override;
  // Rotated BRIEF of the keypoints on the extractor's pyramid.
  void describe(const cv::Mat& gray, std::vector<Keypoint>* keypoints,
                cv::Mat* descriptors) const override;
  // Both on one pyramid (OrbExtractor::extract_and_describe).
  void extract_and_describe(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out,
                            std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const override;

  const OrbExtractor& extractor() const { return extractor_; }

 private:
  OrbExtractor extractor_;
};

}  // namespace geoflow
