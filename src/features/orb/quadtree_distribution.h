// ORB-SLAM-style spatial spreading of detector candidates: split the region into a quadtree
// until it has as many occupied leaves as the budget, then keep the strongest candidate per leaf.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace geoflow {

struct DistributionCandidate {
  float x = 0.0f;
  float y = 0.0f;
  float response = 0.0f;
};

// Returns the indices (ascending) of at most `target` candidates spread over `region` (the
// rectangle [x, x + width) x [y, y + height) the candidates lie in; others are ignored).
// Nodes split breadth-first while that cannot overshoot the target, then in rounds where each
// node splits once, most populated first, until the target is reached; each leaf keeps its
// highest-response candidate (ties: lower index).
// Deterministic.
std::vector<int> distribute_quadtree(const std::vector<DistributionCandidate>& candidates,
                                     const cv::Rect2f& region, int target);

}  // namespace geoflow
