// Random 256-bit ORB-like descriptors for the place-recognition tests (explicit generator, so
// every test draws reproducibly).
#pragma once

#include <cstdint>
#include <random>

#include <opencv2/core.hpp>

namespace geoflow::test {

// `rows` descriptors of 32 uniformly random bytes each (CV_8U, rows x 32).
inline cv::Mat random_descriptors(int rows, std::mt19937_64* rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat d(rows, 32, CV_8U);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(*rng));
  return d;
}

}  // namespace geoflow::test
