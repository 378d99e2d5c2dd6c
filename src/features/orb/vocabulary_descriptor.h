// A 256-bit binary descriptor (one ORB row) held as four 64-bit words, with the Hamming
// distance by popcount: the unit the vocabulary clusters, stores and descends with.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>
#include <vector>

#include "features/popcount_clones.h"

namespace geoflow {

// Byte b of the descriptor row is byte b of the little-endian words, so converting to and from
// the 32 bytes of an ORB row (and of a DBoW2 text line) is a plain copy.
struct BinaryDescriptor {
  std::array<uint64_t, 4> words{};

  static BinaryDescriptor from_bytes(const uint8_t* bytes) {
    BinaryDescriptor d;
    std::memcpy(d.words.data(), bytes, 32);
    return d;
  }
  void to_bytes(uint8_t* bytes) const { std::memcpy(bytes, words.data(), 32); }
  uint8_t byte(int i) const {
    uint8_t b[32];
    to_bytes(b);
    return b[i];
  }
  bool operator==(const BinaryDescriptor& o) const { return words == o.words; }
  bool operator!=(const BinaryDescriptor& o) const { return words != o.words; }
  bool operator<(const BinaryDescriptor& o) const { return words < o.words; }
};

static_assert(sizeof(BinaryDescriptor) == 32, "BinaryDescriptor must be 32 bytes");

inline int hamming_distance(const BinaryDescriptor& a, const BinaryDescriptor& b) {
  return __builtin_popcountll(a.words[0] ^ b.words[0]) +
         __builtin_popcountll(a.words[1] ^ b.words[1]) +
         __builtin_popcountll(a.words[2] ^ b.words[2]) +
         __builtin_popcountll(a.words[3] ^ b.words[3]);
}

// Rows of a CV_8U matrix with 32 columns (ORB descriptors). Throws Error on another type/width.
std::vector<BinaryDescriptor> binary_descriptors_from_mat(const cv::Mat& descriptors);
// The inverse: an N x 32 CV_8U matrix.
cv::Mat binary_descriptors_to_mat(const std::vector<BinaryDescriptor>& descriptors);

}  // namespace geoflow
