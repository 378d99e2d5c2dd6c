// Place-recognition recall on a synthetic revisit: 20 places 2 m apart seen once, then again
// with noisy copies of their descriptors; known counts of queries and true matches, the
// doubling retraining schedule.
#include "loop/place_recall.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "loop/random_descriptors.h"

namespace geoflow {
namespace {

using test::random_descriptors;

struct Revisit {
  std::vector<KeyFrame> keyframes;
  std::vector<SE3> truth;
};

// Keyframes 0..19 at x = 2i m (t = i s), 20..39 back at x = 2(i - 20) with the descriptors of
// keyframe i - 20, each byte flipped in one bit with probability 0.1.
Revisit make_revisit() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> bit(0, 7);
  Revisit r;
  for (int i = 0; i < 40; ++i) {
    KeyFrame kf;
    kf.id = i;
    kf.t_ns = int64_t{i} * 1'000'000'000;
    kf.cameras.resize(1);
    FeatureSet& f = kf.cameras[0].features;
    f.keypoints.resize(300);
    if (i < 20) {
      f.descriptors = random_descriptors(300, &rng);
    } else {
      f.descriptors = r.keyframes[static_cast<std::size_t>(i - 20)].cameras[0].features.descriptors.clone();
      for (int row = 0; row < 300; ++row)
        for (int c = 0; c < 32; ++c)
          if (u(rng) < 0.1) f.descriptors.at<uint8_t>(row, c) ^= static_cast<uint8_t>(1 << bit(rng));
    }
    r.truth.push_back(SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2.0 * (i % 20), 0, 0)));
    r.keyframes.push_back(std::move(kf));
  }
  return r;
}

Vocabulary photo_like_vocabulary() { return test::random_vocabulary(30, 300, 3, 99); }

TEST(PlaceRecall, CountsQueriesAndTrueMatchesOfARevisit) {
  const Revisit r = make_revisit();
  const Vocabulary vocabulary = photo_like_vocabulary();
  PlaceRecallOptions o;
  o.exclude_recent_ns = 1'500'000'000;  // keyframe q sees keyframes 0..q-2
  const PlaceRecallResult fixed = measure_place_recall(r.keyframes, r.truth, vocabulary, RecallVocabulary::kFixed, o);
  EXPECT_EQ(fixed.keyframes, 40u);
  EXPECT_EQ(fixed.queries, 38u);          // 2..39
  EXPECT_EQ(fixed.with_true_match, 20u);  // the revisits (places 2 m apart: none before)
  EXPECT_EQ(fixed.answered, 38u);
  EXPECT_GE(fixed.recall_at_1(), 0.9);  // noisy copies keep most words
  EXPECT_GE(fixed.recall_at_n(), fixed.recall_at_1());
  EXPECT_LE(fixed.precision_at_1(), 20.0 / 38.0 + 1e-12);
  EXPECT_TRUE(fixed.retrainings.empty());

  o.adaptation.min_keyframes = 16;
  const PlaceRecallResult adapted =
      measure_place_recall(r.keyframes, r.truth, vocabulary, RecallVocabulary::kAdapted, o);
  ASSERT_EQ(adapted.retrainings.size(), 2u);  // at 16 and 32 keyframes, never on a query
  EXPECT_EQ(adapted.retrainings[0].keyframes, 16u);
  EXPECT_EQ(adapted.retrainings[0].descriptors, 16u * 300u);
  EXPECT_EQ(adapted.retrainings[1].keyframes, 32u);
  EXPECT_EQ(adapted.with_true_match, 20u);
  EXPECT_GE(adapted.recall_at_1(), 0.9);

  const PlaceRecallResult reweighted =
      measure_place_recall(r.keyframes, r.truth, vocabulary, RecallVocabulary::kReweighted, o);
  ASSERT_EQ(reweighted.retrainings.size(), 2u);
  EXPECT_EQ(reweighted.retrainings[1].words, vocabulary.num_words());
}

TEST(PlaceRecall, AngleBoundsTrueMatches) {
  Revisit r = make_revisit();
  // The revisits face the other way: no true match within 30 degrees.
  for (std::size_t i = 20; i < 40; ++i)
    r.truth[i] = SE3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())), r.truth[i].translation());
  PlaceRecallOptions o;
  o.exclude_recent_ns = 1'500'000'000;
  const PlaceRecallResult res =
      measure_place_recall(r.keyframes, r.truth, photo_like_vocabulary(), RecallVocabulary::kFixed, o);
  EXPECT_EQ(res.with_true_match, 0u);
  EXPECT_EQ(res.top1_true, 0u);
}

}  // namespace
}  // namespace geoflow
