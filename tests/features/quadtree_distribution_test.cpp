// Quadtree spreading: budget, strongest-per-leaf retention, spatial spread, determinism.
#include "features/orb/quadtree_distribution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

namespace geoflow {
namespace {

std::vector<DistributionCandidate> random_candidates(int n, float w, float h, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> x(0, static_cast<int>(w) - 1), y(0, static_cast<int>(h) - 1);
  std::uniform_real_distribution<float> r(7.0f, 100.0f);
  std::vector<DistributionCandidate> c(static_cast<std::size_t>(n));
  for (DistributionCandidate& p : c)
    p = {static_cast<float>(x(rng)), static_cast<float>(y(rng)), r(rng)};
  return c;
}

TEST(QuadtreeDistribution, ReturnsTheTargetCountWhenThereAreEnough) {
  const auto c = random_candidates(5000, 640, 480, 1);
  for (int target : {1, 7, 100, 500, 1200}) {
    const std::vector<int> kept = distribute_quadtree(c, cv::Rect2f(0, 0, 640, 480), target);
    EXPECT_EQ(kept.size(), static_cast<std::size_t>(target));
    EXPECT_TRUE(std::is_sorted(kept.begin(), kept.end()));
    EXPECT_EQ(std::set<int>(kept.begin(), kept.end()).size(), kept.size());
  }
  // Fewer candidates than the target: all of them.
  const auto few = random_candidates(40, 640, 480, 2);
  std::set<std::pair<float, float>> positions;
  for (const auto& p : few) positions.insert({p.x, p.y});
  EXPECT_EQ(distribute_quadtree(few, cv::Rect2f(0, 0, 640, 480), 100).size(), positions.size());
  EXPECT_TRUE(distribute_quadtree(few, cv::Rect2f(0, 0, 640, 480), 0).empty());
  EXPECT_TRUE(distribute_quadtree({}, cv::Rect2f(0, 0, 640, 480), 10).empty());
}

TEST(QuadtreeDistribution, SpreadsCandidatesFromAClusteredDetector) {
  // 90% of the candidates crowd the top-left 100x100 corner with high responses; response
  // ranking alone would keep only those. The quadtree keeps the rest of the image covered.
  auto c = random_candidates(4500, 100, 100, 3);
  for (auto& p : c) p.response += 100.0f;
  const auto rest = random_candidates(500, 640, 480, 4);
  c.insert(c.end(), rest.begin(), rest.end());
  const std::vector<int> kept = distribute_quadtree(c, cv::Rect2f(0, 0, 640, 480), 200);
  ASSERT_EQ(kept.size(), 200u);
  const auto in_corner = std::count_if(kept.begin(), kept.end(), [&](int i) {
    return c[static_cast<std::size_t>(i)].x < 100 && c[static_cast<std::size_t>(i)].y < 100;
  });
  EXPECT_LT(in_corner, 60);
  std::set<int> cells;
  for (int i : kept)
    cells.insert(static_cast<int>(c[static_cast<std::size_t>(i)].y / 80) * 8 +
                 static_cast<int>(c[static_cast<std::size_t>(i)].x / 80));
  EXPECT_GE(cells.size(), 44u);  // of 48
}

TEST(QuadtreeDistribution, KeepsTheStrongestOfCoincidentCandidates) {
  // Pairs at the same pixel can never be split apart; the stronger one must win.
  std::vector<DistributionCandidate> c;
  for (int i = 0; i < 10; ++i) {
    c.push_back({10.0f + 50 * i, 20.0f, 5.0f});
    c.push_back({10.0f + 50 * i, 20.0f, 9.0f});
  }
  const std::vector<int> kept = distribute_quadtree(c, cv::Rect2f(0, 0, 640, 480), 50);
  ASSERT_EQ(kept.size(), 10u);
  for (int i : kept) EXPECT_EQ(c[static_cast<std::size_t>(i)].response, 9.0f);
  // Candidates outside the region are ignored.
  c.push_back({700.0f, 20.0f, 99.0f});
  EXPECT_EQ(distribute_quadtree(c, cv::Rect2f(0, 0, 640, 480), 50).size(), 10u);
}

TEST(QuadtreeDistribution, IsDeterministicAndHandlesTallRegions) {
  const auto c = random_candidates(3000, 200, 800, 5);
  const std::vector<int> a = distribute_quadtree(c, cv::Rect2f(0, 0, 200, 800), 300);
  const std::vector<int> b = distribute_quadtree(c, cv::Rect2f(0, 0, 200, 800), 300);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.size(), 300u);
}

}  // namespace
}  // namespace geoflow
