#include "eval/association.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace geoflow {
namespace {

constexpr int64_t kMs = 1000000;

TEST(Association, ExactAndNearMatches) {
  const std::vector<int64_t> est = {100 * kMs, 200 * kMs, 300 * kMs};
  const std::vector<int64_t> gt = {95 * kMs, 100 * kMs, 205 * kMs, 400 * kMs};
  const auto m = associate_timestamps(est, gt);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].est_index, 0u);
  EXPECT_EQ(m[0].gt_index, 1u);
  EXPECT_EQ(m[0].dt_ns, 0);
  EXPECT_EQ(m[1].est_index, 1u);
  EXPECT_EQ(m[1].gt_index, 2u);
  EXPECT_EQ(m[1].dt_ns, -5 * kMs);
  // 300 ms has no ground truth within 10 ms.
}

TEST(Association, WindowIsInclusive) {
  const auto m = associate_timestamps({0, 100 * kMs}, {10 * kMs, 100 * kMs + 10 * kMs + 1}, 10 * kMs);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].dt_ns, -10 * kMs);
}

TEST(Association, OneToOneTakesTheNearestPairFirst) {
  // Two estimates compete for the single ground truth at 100 ms: the closer one (103) wins, the
  // other (96) gets nothing even though it is within the window.
  const auto m = associate_timestamps({96 * kMs, 103 * kMs}, {101 * kMs}, 10 * kMs);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].est_index, 1u);
  // Greedy by |dt| resolves a chain: est 0 -> gt 0 (1 ms), est 1 -> gt 1 (2 ms) rather than est
  // 1 -> gt 0 (3 ms).
  const auto chain = associate_timestamps({10 * kMs, 14 * kMs}, {11 * kMs, 16 * kMs}, 10 * kMs);
  ASSERT_EQ(chain.size(), 2u);
  EXPECT_EQ(chain[0].gt_index, 0u);
  EXPECT_EQ(chain[1].gt_index, 1u);
}

TEST(Association, HighRateGroundTruth) {
  // 200 Hz ground truth with a 1.3 ms offset, 20 Hz estimate: every estimate matches, |dt| = 1.3 ms
  // or the 3.7 ms on the other side is never chosen.
  std::vector<int64_t> gt, est;
  for (int i = 0; i < 2000; ++i) gt.push_back(i * 5 * kMs + 1300000);
  for (int i = 0; i < 200; ++i) est.push_back(i * 50 * kMs);
  const auto m = associate_timestamps(est, gt);
  ASSERT_EQ(m.size(), 200u);
  for (const auto& x : m) EXPECT_EQ(x.dt_ns, -1300000);
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_GT(m[i].est_index, m[i - 1].est_index);
}

TEST(Association, ZeroWindowMatchesOnlyEqualStamps) {
  const auto m = associate_timestamps({1, 2, 3}, {2, 3, 4}, 0);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].est_index, 1u);
  EXPECT_EQ(m[0].gt_index, 0u);
}

TEST(Association, EmptyInputsGiveNoMatches) {
  EXPECT_TRUE(associate_timestamps({}, {1, 2}).empty());
  EXPECT_TRUE(associate_timestamps({1, 2}, {}).empty());
}

TEST(Association, RejectsUnsortedAndNegativeWindow) {
  EXPECT_THROW(associate_timestamps({2, 1}, {1, 2}), Error);
  EXPECT_THROW(associate_timestamps({1, 2}, {1, 1}), Error);
  EXPECT_THROW(associate_timestamps({1}, {1}, -1), Error);
}

}  // namespace
}  // namespace geoflow
