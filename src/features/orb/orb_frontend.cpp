#include "features/orb/orb_frontend.h"

namespace geoflow {

OrbFrontend::OrbFrontend(const OrbOptions& options) : extractor_(options) {}

void OrbFrontend::extract(const cv::Mat& gray, const cv::Mat& mask, FeatureSet* out) const {
  check_extract_inputs(gray, mask, out);
  out->clear();
  out->kind = DescriptorKind::kBinary256;
  out->image_width = gray.cols;
  out->image_height = gray.rows;
  out->levels = extractor_.options().levels;
  out->scale_factor = extractor_.options().scale_factor;
  extractor_.extract(gray, mask, &out->keypoints, &out->descriptors);
}

}  // namespace geoflow
