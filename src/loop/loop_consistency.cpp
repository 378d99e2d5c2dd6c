#include "loop/loop_consistency.h"

#include <algorithm>

#include "common/error.h"

namespace geoflow {

LoopConsistency::LoopConsistency(int required_queries, int connected_min_shared)
    : required_(required_queries), connected_min_shared_(connected_min_shared) {
  if (required_queries < 1) throw Error("loop consistency: required_queries must be >= 1");
}

std::vector<PlaceCandidate> LoopConsistency::update(const Map& map,
                                                    const std::vector<PlaceCandidate>& candidates) {
  std::vector<PlaceCandidate> accepted;
  if (candidates.empty()) {
    groups_.clear();
    return accepted;
  }
  std::vector<Group> current;
  for (const PlaceCandidate& c : candidates) {
    Group g;
    g.keyframes.insert(c.keyframe);
    for (const auto& [id, shared] : map.covisible_keyframes(c.keyframe, connected_min_shared_)) {
      (void)shared;
      g.keyframes.insert(id);
    }
    g.count = 1;
    for (const Group& previous : groups_) {
      const bool overlaps = std::any_of(g.keyframes.begin(), g.keyframes.end(),
                                        [&](KeyFrameId id) { return previous.keyframes.count(id) > 0; });
      if (!overlaps) continue;
      if (previous.count + 1 > g.count) g.count = previous.count + 1;
    }
    // Proposed at every query while the area stays consistent (ORB-SLAM's rule): a rejected
    // verification must not end the area's chance, or one false candidate early in a chain of
    // overlapping groups would silence the true revisit that the chain later reaches.
    if (g.count >= required_) accepted.push_back(c);
    current.push_back(std::move(g));
  }
  groups_ = std::move(current);
  return accepted;
}

}  // namespace geoflow
