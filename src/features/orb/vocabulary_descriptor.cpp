#include "features/orb/vocabulary_descriptor.h"

#include <string>

#include "common/error.h"

namespace geoflow {

std::vector<BinaryDescriptor> binary_descriptors_from_mat(const cv::Mat& descriptors) {
  std::vector<BinaryDescriptor> out;
  if (descriptors.empty()) return out;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != 32) {
    throw Error("binary descriptors must be CV_8U with 32 columns (256 bits), got type " +
                std::to_string(descriptors.type()) + " with " + std::to_string(descriptors.cols) +
                " columns");
  }
  out.reserve(static_cast<std::size_t>(descriptors.rows));
  for (int r = 0; r < descriptors.rows; ++r) {
    out.push_back(BinaryDescriptor::from_bytes(descriptors.ptr<uint8_t>(r)));
  }
  return out;
}

cv::Mat binary_descriptors_to_mat(const std::vector<BinaryDescriptor>& descriptors) {
  cv::Mat out(static_cast<int>(descriptors.size()), 32, CV_8UC1);
  for (int r = 0; r < out.rows; ++r)
    descriptors[static_cast<std::size_t>(r)].to_bytes(out.ptr<uint8_t>(r));
  return out;
}

}  // namespace geoflow
