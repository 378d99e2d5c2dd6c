// Flat k-medians of binary descriptors under the Hamming distance (k-means++ seeding,
// majority-vote bit centroids): one split of the vocabulary tree.
#pragma once

#include <cstdint>
#include <vector>

#include "features/orb/vocabulary_descriptor.h"

namespace geoflow {

struct KMediansOptions {
  int k = 10;
  // Assignment/update rounds at most; the loop also stops when no assignment changes.
  int max_iterations = 30;
};

struct KMediansResult {
  // Cluster centres (none empty; fewer than k when there are fewer distinct descriptors).
  std::vector<BinaryDescriptor> centres;
  // Per member (same order as `members`): index of its centre. Each member's centre is the
  // first nearest one (Hamming, smallest index on ties), so descending a tree built from
  // these clusters reproduces them.
  std::vector<int> assignment;
  int iterations = 0;
  bool converged = false;
};

// Bitwise majority vote: bit b is set when at least half of the descriptors have it (DBoW2's
// rule, ties set). Empty input gives all zeros.
BinaryDescriptor bitwise_median(const std::vector<BinaryDescriptor>& all,
                                const std::vector<uint32_t>& members);

// Clusters all[members[i]]. With at most k distinct descriptors every distinct one is its own
// centre (in first-appearance order). Otherwise: greedy k-means++ seeding from `seed` (first
// centre uniform; each next one the best of 2 + ln k candidates drawn with probability
// proportional to the squared distance to the nearest chosen centre), then assignment / median
// rounds; a centre left without members restarts at the member farthest from its centre. The
// result always ends with an assignment to the returned centres. Deterministic for
// (inputs, options, seed).
KMediansResult binary_kmedians(const std::vector<BinaryDescriptor>& all,
                               const std::vector<uint32_t>& members, const KMediansOptions& options,
                               uint64_t seed);

}  // namespace geoflow
