// Bag-of-words vectors: known answers for every DBoW2 score and normalisation, and the BoW
// database (inverted index) against brute-force scoring.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "common/error.h"
#include "features/orb/bow_database.h"
#include "features/orb/bow_vector.h"

namespace geoflow {
namespace {

TEST(BowScore, KnownAnswers) {
  const BowVector a = {{1, 0.5}, {2, 0.5}};
  const BowVector b = {{2, 0.5}, {3, 0.5}};
  const BowVector c = {{7, 0.25}, {9, 0.75}};
  const BowVector d = {{1, 0.25}, {2, 0.75}};
  EXPECT_DOUBLE_EQ(bow_l1_score(a, a), 1.0);
  EXPECT_DOUBLE_EQ(bow_l1_score(a, c), 0.0);
  EXPECT_DOUBLE_EQ(bow_l1_score(a, b), 0.5);   // |a - b|_1 = 0.5 + 0 + 0.5
  EXPECT_DOUBLE_EQ(bow_l1_score(a, d), 0.75);  // |a - d|_1 = 0.25 + 0.25
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kL1, d, a), 0.75);
  EXPECT_DOUBLE_EQ(bow_l1_score(a, BowVector()), 0.0);
  // L2 on L2-normalised vectors: 1 - sqrt(1 - a.b).
  BowVector a2 = a, b2 = b;
  normalize_bow(&a2, 2);
  normalize_bow(&b2, 2);
  // 1 - sqrt(1 - x) turns the last-bit rounding of x = a.a into ~1e-8 (DBoW2's formula).
  EXPECT_NEAR(bow_score(BowScoring::kL2, a2, a2), 1.0, 1e-7);
  EXPECT_NEAR(bow_score(BowScoring::kL2, a2, b2), 1.0 - std::sqrt(0.5), 1e-12);
  EXPECT_EQ(bow_score(BowScoring::kL2, a2, c), 0.0);
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kChiSquare, a, a), 1.0);
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kChiSquare, a, d), 2.0 * (0.125 / 0.75 + 0.375 / 1.25));
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kBhattacharyya, a, a), 1.0);
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kBhattacharyya, a, d),
                   std::sqrt(0.125) + std::sqrt(0.375));
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kDotProduct, a, d), 0.125 + 0.375);
  EXPECT_DOUBLE_EQ(bow_score(BowScoring::kKl, a, a), 0.0);
  EXPECT_NEAR(bow_score(BowScoring::kKl, a, d), 0.5 * std::log(2.0) + 0.5 * std::log(0.5 / 0.75),
              1e-15);
  EXPECT_NEAR(bow_score(BowScoring::kKl, a, b), 0.5 * (std::log(0.5) - bow_kl_log_epsilon()),
              1e-12);
  BowVector n = {{1, 2.0}, {4, -2.0}};
  normalize_bow(&n, 1);
  EXPECT_DOUBLE_EQ(n.at(1), 0.5);
  EXPECT_DOUBLE_EQ(n.at(4), -0.5);
  EXPECT_EQ(bow_scoring_norm(BowScoring::kDotProduct), 0);
  EXPECT_EQ(bow_scoring_norm(BowScoring::kL2), 2);
  EXPECT_EQ(bow_scoring_norm(BowScoring::kChiSquare), 1);
}

BowVector random_bow(std::mt19937_64& rng, int words, uint32_t vocabulary_size, int norm) {
  std::uniform_int_distribution<uint32_t> word(0, vocabulary_size - 1);
  std::uniform_real_distribution<double> weight(0.1, 1.0);
  BowVector v;
  for (int i = 0; i < words; ++i) v[word(rng)] += weight(rng);
  normalize_bow(&v, norm);
  return v;
}

TEST(BowDatabase, QueryMatchesBruteForceScoringForEveryScoring) {
  for (BowScoring scoring : {BowScoring::kL1, BowScoring::kL2, BowScoring::kChiSquare,
                             BowScoring::kBhattacharyya, BowScoring::kDotProduct}) {
    std::mt19937_64 rng(static_cast<uint64_t>(scoring) + 1);
    BowDatabase db(scoring);
    std::vector<BowVector> entries;
    for (int i = 0; i < 60; ++i) {
      entries.push_back(random_bow(rng, 40, 300, bow_scoring_norm(scoring)));
      EXPECT_EQ(db.add(entries.back()), static_cast<uint32_t>(i));
    }
    const BowVector q = random_bow(rng, 40, 300, bow_scoring_norm(scoring));
    const auto results = db.query(q, 1000);
    std::vector<std::pair<double, uint32_t>> expected;
    for (uint32_t i = 0; i < entries.size(); ++i) {
      int shared = 0;
      for (const auto& e : q) shared += entries[i].count(e.first) ? 1 : 0;
      if (shared > 0) expected.emplace_back(-bow_score(scoring, q, entries[i]), i);
    }
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(results.size(), expected.size()) << bow_scoring_name(scoring);
    for (std::size_t r = 0; r < results.size(); ++r) {
      EXPECT_NEAR(results[r].score, -expected[r].first, 1e-12) << bow_scoring_name(scoring);
      EXPECT_EQ(results[r].id, expected[r].second);
    }
    const auto top5 = db.query(q, 5);
    ASSERT_EQ(top5.size(), 5u);
    for (std::size_t r = 0; r < 5; ++r) EXPECT_EQ(top5[r].id, results[r].id);
  }
  EXPECT_THROW((void)BowDatabase(BowScoring::kKl), Error);  // (void): clang reads a declaration
}

TEST(BowDatabase, AddQueryEraseAndSharedWords) {
  BowDatabase db;
  const uint32_t a = db.add({{1, 0.5}, {2, 0.5}});
  const uint32_t b = db.add({{2, 0.5}, {3, 0.5}});
  const uint32_t c = db.add({{7, 1.0}});
  EXPECT_EQ(db.size(), 3u);
  auto r = db.query({{1, 0.5}, {2, 0.5}}, 10);
  ASSERT_EQ(r.size(), 2u);  // c shares nothing
  EXPECT_EQ(r[0].id, a);
  EXPECT_DOUBLE_EQ(r[0].score, 1.0);
  EXPECT_EQ(r[0].shared_words, 2);
  EXPECT_EQ(r[1].id, b);
  EXPECT_DOUBLE_EQ(r[1].score, 0.5);
  EXPECT_EQ(r[1].shared_words, 1);
  EXPECT_EQ(db.query({{1, 0.5}, {2, 0.5}}, 10, 0.75).size(), 1u);
  EXPECT_EQ(db.postings(2).size(), 2u);
  db.erase(a);
  EXPECT_FALSE(db.contains(a));
  EXPECT_THROW(db.erase(a), Error);
  EXPECT_THROW(db.entry(a), Error);
  EXPECT_EQ(db.size(), 2u);
  EXPECT_TRUE(db.postings(1).empty());
  r = db.query({{1, 0.5}, {2, 0.5}}, 10);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].id, b);
  EXPECT_EQ(db.add({{7, 1.0}}), 3u);  // ids are not reused
  r = db.query({{7, 1.0}}, 10);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, c);  // tie broken by id
  EXPECT_EQ(r[1].id, 3u);
  db.clear();
  EXPECT_EQ(db.size(), 0u);
  EXPECT_TRUE(db.query({{7, 1.0}}, 10).empty());
}

}  // namespace
}  // namespace geoflow
