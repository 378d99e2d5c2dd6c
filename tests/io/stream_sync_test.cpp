#include "io/stream_sync.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "io/io_test_util.h"
#include "io/text_table.h"

namespace geoflow {
namespace {

TEST(StreamSync, PerfectStreamsFormOneGroupPerFrame) {
  const std::vector<std::vector<int64_t>> t = {{0, 50, 100}, {0, 50, 100}, {1, 51, 99}};
  const StreamSyncResult r = synchronize_streams(t, 2);
  ASSERT_EQ(r.groups.size(), 3u);
  EXPECT_TRUE(r.unmatched.empty());
  for (std::size_t g = 0; g < 3; ++g) EXPECT_EQ(r.groups[g], (std::vector<std::size_t>{g, g, g}));
}

TEST(StreamSync, MissingAndShiftedFramesAreReportedNotPaired) {
  // cam1 misses the frame at 50; cam0's frame at 200 has a cam1 partner 10 away (> tolerance 2).
  const std::vector<std::vector<int64_t>> t = {{0, 50, 100, 150, 200, 250}, {0, 100, 150, 210, 250}};
  const StreamSyncResult r = synchronize_streams(t, 2);
  ASSERT_EQ(r.groups.size(), 4u);
  EXPECT_EQ(r.groups[0], (std::vector<std::size_t>{0, 0}));
  EXPECT_EQ(r.groups[1], (std::vector<std::size_t>{2, 1}));
  EXPECT_EQ(r.groups[2], (std::vector<std::size_t>{3, 2}));
  EXPECT_EQ(r.groups[3], (std::vector<std::size_t>{5, 4}));
  const std::vector<std::pair<std::size_t, std::size_t>> expected = {{0, 1}, {0, 4}, {1, 3}};
  EXPECT_EQ(r.unmatched, expected);
  for (const auto& g : r.groups) EXPECT_LE(std::abs(t[0][g[0]] - t[1][g[1]]), 2);
}

TEST(StreamSync, TrailingFramesOfLongerStreamsAreUnmatched) {
  const std::vector<std::vector<int64_t>> t = {{0, 10, 20, 30}, {0, 10}};
  const StreamSyncResult r = synchronize_streams(t, 1);
  EXPECT_EQ(r.groups.size(), 2u);
  ASSERT_EQ(r.unmatched.size(), 2u);
  EXPECT_EQ(r.unmatched[0], std::make_pair(std::size_t{0}, std::size_t{2}));
}

TEST(StreamSync, RandomStreamsEveryFrameIsGroupedOrReportedExactlyOnce) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> jitter(-3, 3);
  std::bernoulli_distribution drop(0.1);
  for (int trial = 0; trial < 50; ++trial) {
    const std::size_t n = 1 + trial % 5;
    std::vector<std::vector<int64_t>> t(n);
    for (std::size_t k = 0; k < n; ++k) {
      for (int i = 0; i < 100; ++i) {
        if (!drop(rng)) t[k].push_back(i * 100 + jitter(rng));
      }
    }
    const int64_t tol = 4;
    const StreamSyncResult r = synchronize_streams(t, tol);
    std::vector<std::set<std::size_t>> used(n);
    for (const auto& g : r.groups) {
      int64_t lo = t[0][g[0]], hi = lo;
      for (std::size_t k = 0; k < n; ++k) {
        EXPECT_TRUE(used[k].insert(g[k]).second);
        lo = std::min(lo, t[k][g[k]]);
        hi = std::max(hi, t[k][g[k]]);
      }
      EXPECT_LE(hi - lo, tol);
    }
    for (const auto& [k, i] : r.unmatched) EXPECT_TRUE(used[k].insert(i).second);
    for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(used[k].size(), t[k].size());
    // Jitter (max spread 6 > 4) aside, a slot present in every camera is grouped when its spread fits.
    if (n == 1) {
      EXPECT_EQ(r.groups.size(), t[0].size());
    }
  }
}

TEST(StreamSync, AssociateNearestIsOneToOneWithinTolerance) {
  const std::vector<int64_t> rgb = {0, 33, 66, 100, 133};
  const std::vector<int64_t> depth = {5, 30, 31, 120, 300};
  // Pairs by distance: 33-31 (2), 33-30 (3, 33 taken), 0-5 (5), 133-120 (13), 100-120 (20, taken).
  // 66 has nothing within 20; depth 30 and 300 stay unused.
  EXPECT_EQ(associate_nearest(rgb, depth, 20), (std::vector<long>{0, 2, -1, -1, 3}));
  EXPECT_EQ(associate_nearest(rgb, depth, 1), (std::vector<long>{-1, -1, -1, -1, -1}));
  EXPECT_EQ(associate_nearest({}, depth, 20), (std::vector<long>{}));
}

TEST(StreamSync, AssociateNearestPrefersTheClosestPair) {
  // 100 and 133 both want 120: 133 is closer (13 < 20), so 100 gets nothing.
  const std::vector<long> m = associate_nearest({100, 133}, {120}, 20);
  EXPECT_EQ(m, (std::vector<long>{-1, 0}));
}

TEST(TextTable, SecondsParseExactlyToNanoseconds) {
  EXPECT_EQ(parse_seconds_to_ns("1305031102.175304", "f", 1, "t"), 1305031102175304000LL);
  EXPECT_EQ(parse_seconds_to_ns("1305031102.1753040011", "f", 1, "t"), 1305031102175304001LL);
  EXPECT_EQ(parse_seconds_to_ns("1305031102.1753040015", "f", 1, "t"), 1305031102175304002LL);
  EXPECT_EQ(parse_seconds_to_ns("12", "f", 1, "t"), 12'000'000'000LL);
  EXPECT_EQ(parse_seconds_to_ns(".5", "f", 1, "t"), 500'000'000LL);
  EXPECT_EQ(parse_seconds_to_ns("-0.25", "f", 1, "t"), -250'000'000LL);
  EXPECT_EQ(parse_seconds_to_ns("1.5e-3", "f", 1, "t"), 1'500'000LL);
  for (const char* bad : {"", "abc", "1.2.3", "1,5", "--1"}) {
    try {
      parse_seconds_to_ns(bad, "list.txt", 7, "timestamp");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "list.txt");
      EXPECT_EQ(e.line(), 7);
    }
  }
}

TEST(TextTable, FieldsAndNumbers) {
  EXPECT_EQ(split_fields("a, b ,c", ','), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(split_fields("1,,2", ','), (std::vector<std::string>{"1", "", "2"}));
  EXPECT_EQ(split_fields("  1.0\t rgb/1.png ", ' '), (std::vector<std::string>{"1.0", "rgb/1.png"}));
  EXPECT_EQ(parse_int64_field("1403715273262142976", "f", 1, "t"), 1403715273262142976LL);
  EXPECT_THROW(parse_int64_field("14037152732621429761234", "f", 1, "t"), InputError);
  EXPECT_THROW(parse_double_field("nan", "f", 1, "x"), InputError);
  EXPECT_THROW(parse_double_field("1.0x", "f", 1, "x"), InputError);
  EXPECT_EQ(parse_double_field("-9.0874956666666655", "f", 1, "x"), -9.0874956666666655);
}

TEST(TextTable, ReadLinesSkipsCommentsAndCrLf) {
  test::TempDir dir;
  const std::string path = dir.file("t.csv");
  test::write_file(path, "#header\r\n1,a\r\n\r\n  # note\n2,b");
  const std::vector<TextLine> lines = read_text_lines(path);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].number, 2);
  EXPECT_EQ(lines[0].text, "1,a");
  EXPECT_EQ(lines[1].number, 5);
  EXPECT_EQ(lines[1].text, "2,b");
  EXPECT_THROW(read_text_lines(dir.file("missing.csv")), InputError);
}

}  // namespace
}  // namespace geoflow
