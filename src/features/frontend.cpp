#include "features/frontend.h"

#include <string>

#include "common/error.h"
#include "features/matcher.h"

namespace geoflow {

void FeatureFrontend::describe(const cv::Mat&, std::vector<Keypoint>*, cv::Mat*) const {
  throw Error("feature front-end '" + name() + "' cannot describe given keypoints");
}

void FeatureFrontend::extract_and_describe(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out,
                                           std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const {
  describe(gray, keypoints, descriptors);
  extract(gray, mask, out);
}

double FeatureFrontend::descriptor_distance(const cv::Mat& a_row, const cv::Mat& b_row) const {
  return geoflow::descriptor_distance(descriptor_kind(), a_row, b_row);
}

std::vector<Match> FeatureFrontend::match(const FeatureSet& a, const FeatureSet& b,
                                          const MatchOptions& options) const {
  return match_brute_force(a, b, options);
}

std::vector<Match> FeatureFrontend::match_in_windows(const cv::Mat& query_descriptors,
                                                     const std::vector<WindowQuery>& windows,
                                                     const FeatureSet& train,
                                                     const WindowMatchOptions& options,
                                                     const KeypointGrid* grid) const {
  return geoflow::match_in_windows(descriptor_kind(), query_descriptors, windows, train, options,
                                   grid);
}

void FeatureFrontend::check_extract_inputs(const cv::Mat& gray, const cv::Mat& mask,
                                           FeatureSet* out) {
  if (out == nullptr) throw Error("feature extraction: output FeatureSet is null");
  if (gray.empty()) throw Error("feature extraction: the image is empty");
  if (gray.type() != CV_8UC1) {
    throw Error("feature extraction: expected an 8-bit single-channel (CV_8UC1) image, got " +
                std::to_string(gray.channels()) + " channel(s) of depth " +
                std::to_string(gray.depth()));
  }
  if (!mask.empty()) {
    if (mask.type() != CV_8UC1) throw Error("feature extraction: the mask must be CV_8UC1");
    if (mask.size() != gray.size()) {
      throw Error("feature extraction: mask is " + std::to_string(mask.cols) + "x" +
                  std::to_string(mask.rows) + " but the image is " + std::to_string(gray.cols) +
                  "x" + std::to_string(gray.rows));
    }
  }
}

}  // namespace geoflow
