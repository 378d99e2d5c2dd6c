#include "features/orb/orb_frontend.h"

#include "common/error.h"

namespace geoflow {

OrbFrontend::OrbFrontend(const OrbOptions& options) : extractor_(options) {}

namespace {

void prepare(const OrbOptions& options, const cv::Mat& gray, FeatureSet* out) {
  out->clear();
  out->kind = DescriptorKind::kBinary256;
  out->image_width = gray.cols;
  out->image_height = gray.rows;
  out->levels = options.levels;
  out->scale_factor = options.scale_factor;
}

}  // namespace

void OrbFrontend::extract(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out) const {
  check_extract_inputs(gray, mask, out);
  prepare(extractor_.options(), gray, out);
  extractor_.extract(gray, mask, &out->keypoints, &out->descriptors);
}

void OrbFrontend::describe(const cv::Mat& gray, std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const {
  extractor_.describe(gray, keypoints, descriptors);
}

void OrbFrontend::extract_and_describe(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out,
                                       std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const {
  check_extract_inputs(gray, mask, out);
  if (keypoints == nullptr || descriptors == nullptr) throw Error("ORB extract_and_describe: null output");
  prepare(extractor_.options(), gray, out);
  extractor_.extract_and_describe(gray, mask, &out->keypoints, &out->descriptors, keypoints, descriptors);
}

}  // namespace geoflow
