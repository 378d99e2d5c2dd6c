// least_median_distance_index against the direct definition (every pairwise distance in double,
// nth_element per row, first index on ties), for binary and float rows, small and large sets,
// and sets full of ties; errors for malformed rows.
#include "map/descriptor_medoid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

#include "common/error.h"
#include "features/matcher.h"

namespace geoflow {
namespace {

std::size_t reference_index(DescriptorKind kind, const cv::Mat& rows) {
  const auto n = static_cast<std::size_t>(rows.rows);
  std::size_t best_i = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> d;
    for (std::size_t j = 0; j < n; ++j) {
      d.push_back(descriptor_distance(kind, rows.row(static_cast<int>(i)), rows.row(static_cast<int>(j))));
    }
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>((n - 1) / 2), d.end());
    if (d[(n - 1) / 2] < best) {
      best = d[(n - 1) / 2];
      best_i = i;
    }
  }
  return best_i;
}

std::vector<const uint8_t*> pointers(const cv::Mat& rows) {
  std::vector<const uint8_t*> out;
  for (int r = 0; r < rows.rows; ++r) out.push_back(rows.ptr<uint8_t>(r));
  return out;
}

// n binary rows: noisy copies of a few centres (some rows exact copies, so ties abound).
cv::Mat binary_rows(int n, int centres, double flip, std::mt19937_64* rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::bernoulli_distribution flip_bit(flip);
  cv::Mat c(centres, 32, CV_8U);
  for (int r = 0; r < centres; ++r)
    for (int b = 0; b < 32; ++b) c.at<uint8_t>(r, b) = static_cast<uint8_t>(byte(*rng));
  cv::Mat rows(n, 32, CV_8U);
  for (int r = 0; r < n; ++r) {
    for (int b = 0; b < 32; ++b) {
      uint8_t v = c.at<uint8_t>(r % centres, b);
      for (int bit = 0; bit < 8; ++bit) v ^= flip_bit(*rng) ? static_cast<uint8_t>(1u << bit) : 0;
      rows.at<uint8_t>(r, b) = v;
    }
  }
  return rows;
}

TEST(LeastMedianDistanceIndex, BinaryRowsMatchTheDirectDefinition) {
  std::mt19937_64 rng(11);
  for (int n : {1, 2, 3, 4, 5, 8, 17, 40, 63, 64, 65, 150, 301}) {
    for (int centres : {1, 3}) {
      for (double flip : {0.0, 0.02, 0.2}) {
        const cv::Mat rows = binary_rows(n, centres, flip, &rng);
        EXPECT_EQ(least_median_distance_index(DescriptorKind::kBinary256, pointers(rows), 32),
                  reference_index(DescriptorKind::kBinary256, rows))
            << "n " << n << " centres " << centres << " flip " << flip;
      }
    }
  }
}

TEST(LeastMedianDistanceIndex, FloatRowsMatchTheDirectDefinition) {
  std::mt19937_64 rng(12);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int n : {1, 2, 3, 6, 31}) {
    cv::Mat rows(n, 16, CV_32F);
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < 16; ++c) rows.at<float>(r, c) = g(rng);
    EXPECT_EQ(least_median_distance_index(DescriptorKind::kFloat, pointers(rows), 16 * 4),
              reference_index(DescriptorKind::kFloat, rows))
        << n;
  }
}

TEST(LeastMedianDistanceIndex, EmptyAndMalformedRows) {
  EXPECT_EQ(least_median_distance_index(DescriptorKind::kBinary256, {}, 32), 0u);
  std::mt19937_64 rng(13);
  const cv::Mat rows = binary_rows(4, 2, 0.1, &rng);
  EXPECT_THROW(least_median_distance_index(DescriptorKind::kBinary256, pointers(rows), 16), Error);
  EXPECT_THROW(least_median_distance_index(DescriptorKind::kFloat, pointers(rows), 30), Error);
}

}  // namespace
}  // namespace geoflow
