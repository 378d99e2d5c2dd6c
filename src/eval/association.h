// Timestamp association between an estimated and a ground-truth trajectory: one-to-one
// nearest-neighbour pairs within a maximum time difference, as TUM's associate.py does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace geoflow {

constexpr int64_t kDefaultMaxAssociationDtNs = 10'000'000;  // 10 ms

struct TimestampMatch {
  std::size_t est_index = 0;
  std::size_t gt_index = 0;
  int64_t dt_ns = 0;  // t_est - t_gt
};

// Candidate pairs with |t_est - t_gt| <= max_dt_ns are accepted greedily by increasing |dt|
// (ties: earlier estimate, then earlier ground truth), each timestamp used at most once.
// Result sorted by est_index. Both inputs must be strictly increasing and max_dt_ns >= 0,
// else geoflow::Error.
std::vector<TimestampMatch> associate_timestamps(const std::vector<int64_t>& est_ns,
                                                 const std::vector<int64_t>& gt_ns,
                                                 int64_t max_dt_ns = kDefaultMaxAssociationDtNs);

}  // namespace geoflow
