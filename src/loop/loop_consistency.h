// ORB-SLAM's temporal consistency check for loop candidates: a candidate is accepted once its
// covisibility group has overlapped a candidate group of each of the last k queries.
#pragma once

#include <set>
#include <vector>

#include "loop/place_database.h"
#include "map/map.h"

namespace geoflow {

class LoopConsistency {
 public:
  // required_queries: consecutive queries (this one included) that must each hold a
  // candidate in the same area (ORB-SLAM: 3 after the first, i.e. 4 here would match its
  // mnCovisibilityConsistencyTh = 3). Throws Error unless >= 1.
  explicit LoopConsistency(int required_queries = 3, int connected_min_shared = 15);

  // Feeds the candidates of the next query (in query order). A candidate's group is it and its
  // connected keyframes; it extends every previous group it shares a keyframe with (its count is
  // one more than theirs, the largest wins) or starts a new group. Returns the candidates whose
  // count reached required_queries, at every query while they stay consistent (the caller resets
  // after a closed loop). No candidates: the history is cleared (ORB-SLAM's rule).
  std::vector<PlaceCandidate> update(const Map& map, const std::vector<PlaceCandidate>& candidates);
  void reset() { groups_.clear(); }

 private:
  struct Group {
    std::set<KeyFrameId> keyframes;
    int count = 0;
  };
  int required_;
  int connected_min_shared_;
  std::vector<Group> groups_;
};

}  // namespace geoflow
