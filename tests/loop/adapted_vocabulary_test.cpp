// The run-adapted vocabulary: the depth rule and the doubling schedule (known answers), and a
// retraining followed by re-indexing that leaves every keyframe its own top-1 in the database.
#include "loop/adapted_vocabulary.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "loop/loop_closer.h"
#include "sim/rig_presets.h"
#include "loop/unified_descriptor.h"

#include "loop/random_descriptors.h"

namespace geoflow {
namespace {

using test::random_descriptors;

// A k 10, L 2 vocabulary that has never seen the map's descriptors (as the default has not).
Vocabulary other_vocabulary(int images, uint64_t seed) { return test::random_vocabulary(images, 200, 2, seed); }

// A keyframe at t_ns of `cameras` cameras with 150 random descriptors each.
std::unique_ptr<KeyFrame> random_keyframe(int64_t t_ns, int cameras, std::mt19937_64* rng) {
  auto kf = std::make_unique<KeyFrame>();
  kf->t_ns = t_ns;
  kf->cameras.resize(static_cast<std::size_t>(cameras));
  for (KeyFrameCamera& cam : kf->cameras) {
    cam.features.keypoints.resize(150);
    cam.features.descriptors = random_descriptors(150, rng);
    cam.resize_associations();
  }
  return kf;
}

// `count` such keyframes of two cameras, 0.1 s apart.
void fill_map(Map* map, int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (int k = 0; k < count; ++k) map->add_keyframe(random_keyframe(int64_t{k} * 100'000'000, 2, &rng));
}

TEST(AdaptedVocabulary, DepthFollowsTheDescriptorCount) {
  VocabularyAdaptationOptions o;  // k 10, 8 descriptors a word, L in [2, 6]
  EXPECT_EQ(adapted_vocabulary_levels(100, o), 2);        // floor
  EXPECT_EQ(adapted_vocabulary_levels(7'999, o), 2);      // 1000 words need 8000
  EXPECT_EQ(adapted_vocabulary_levels(8'000, o), 3);
  EXPECT_EQ(adapted_vocabulary_levels(50'000, o), 3);     // 10^4 words would need 80k
  EXPECT_EQ(adapted_vocabulary_levels(80'000, o), 4);
  EXPECT_EQ(adapted_vocabulary_levels(1'000'000, o), 5);
  EXPECT_EQ(adapted_vocabulary_levels(100'000'000, o), 6);  // ceiling
  o.descriptors_per_word = 2.0;
  EXPECT_EQ(adapted_vocabulary_levels(50'000, o), 4);
  o.descriptors_per_word = 0.0;
  EXPECT_THROW(adapted_vocabulary_levels(50'000, o), Error);
}

TEST(AdaptedVocabulary, RetrainsAtDoublingKeyframeCounts) {
  VocabularyAdaptationOptions o;
  o.min_keyframes = 16;
  std::vector<std::size_t> points;
  for (std::size_t n = 0; n <= 300; ++n)
    if (is_adaptation_point(n, o)) points.push_back(n);
  EXPECT_EQ(points, (std::vector<std::size_t>{16, 32, 64, 128, 256}));
}

TEST(AdaptedVocabulary, ReindexedDatabaseFindsEveryKeyframeAsItsOwnTop1) {
  Map map;
  fill_map(&map, 40, 3);
  // The vocabulary before: trained on other descriptors (as the default is on photos).
  const Vocabulary before = other_vocabulary(20, 11);

  PlaceDatabase database(before.scoring());
  const std::vector<KeyFrameId> ids = map.keyframe_ids();
  for (KeyFrameId id : ids) {
    compute_keyframe_descriptors(before, map.keyframe(id), 1);
    if (id != ids.back()) database.add(*map.keyframe(id));  // the newest one is not indexed yet
  }

  VocabularyAdaptationOptions o;
  o.descriptors_per_word = 8.0;  // 12 000 descriptors: L 3
  const Vocabulary adapted = train_adapted_vocabulary(keyframe_training_images(good_keyframes(map)), before, o);
  EXPECT_EQ(adapted.levels(), 3);
  EXPECT_EQ(adapted.scoring(), before.scoring());
  EXPECT_EQ(before.num_words(), 100u);
  EXPECT_EQ(adapted.num_words(), 1000u);
  // The same keyframes train the same tree (seeded).
  EXPECT_EQ(train_adapted_vocabulary(keyframe_training_images(good_keyframes(map)), before, o).num_nodes(),
            adapted.num_nodes());

  EXPECT_EQ(reindex_place_database(&map, adapted, 1, &database), ids.size() - 1);
  EXPECT_FALSE(database.contains(ids.back()));
  for (KeyFrameId id : ids) {
    const KeyFrame& kf = *map.keyframe(id);
    ASSERT_FALSE(kf.unified_descriptor.bow.empty());
    for (const auto& [word, weight] : kf.unified_descriptor.bow) ASSERT_LT(word, adapted.num_words());
    // The stored vector is the adapted vocabulary's one: a fresh transform gives the same.
    KeyFrame copy = kf;
    compute_keyframe_descriptors(adapted, &copy, 1);
    EXPECT_EQ(copy.unified_descriptor.bow, kf.unified_descriptor.bow);
    if (id == ids.back()) continue;
    const auto ranked = database.rank(database.descriptor_of(kf));
    ASSERT_FALSE(ranked.empty());
    EXPECT_EQ(ranked.front().keyframe, id);
    EXPECT_NEAR(ranked.front().score, 1.0, 1e-9);
  }
}

// The loop closer fed keyframe by keyframe with adaptation from 8 keyframes: it retrains at 8
// and 16, swaps its vocabulary and keeps every keyframe it processed in its database, each the
// top-1 answer to its own (re-computed) descriptor.
TEST(AdaptedVocabulary, LoopCloserRetrainsAndKeepsItsDatabaseConsistent) {
  Map map;
  const auto before = std::make_shared<const Vocabulary>(other_vocabulary(20, 19));
  std::mt19937_64 rng(20);  // the keyframes' descriptors
  auto rig = std::make_shared<const Rig>(make_rig3_fisheye());
  const OrbFrontend orb;
  LoopCloserOptions o;
  o.adapt_vocabulary = true;
  o.adaptation.min_keyframes = 8;
  o.adaptation.descriptors_per_word = 4.0;
  o.global_ba = false;
  LoopCloser closer(&map, before, orb, rig, o);
  // As the system feeds it: a keyframe enters the map, then goes to the closer.
  for (int k = 0; k < 20; ++k) {
    const KeyFrameId id = map.add_keyframe(random_keyframe(int64_t{k} * 100'000'000, 3, &rng));
    closer.process_keyframe(id, false);
    closer.adapt_vocabulary_if_due();
  }
  const auto& a = closer.stats().adaptations;
  ASSERT_EQ(a.size(), 2u);  // 20 keyframes: at 8 and 16
  EXPECT_EQ(a[0].keyframes, 8u);
  EXPECT_EQ(a[1].keyframes, 16u);
  EXPECT_EQ(a[1].descriptors, 16u * 3u * 150u);
  EXPECT_EQ(a[1].levels, 3);  // 7200 / 4 = 1800 words allowed: 10^3
  EXPECT_NE(closer.vocabulary(), before);
  EXPECT_EQ(closer.vocabulary()->num_words(), a[1].words);
  EXPECT_FALSE(closer.adapt_vocabulary_if_due());  // not before 32
  const PlaceDatabase& database = closer.database();
  ASSERT_EQ(database.size(), 20u);
  for (KeyFrameId id : map.keyframe_ids()) {
    KeyFrame copy = *map.keyframe(id);
    compute_keyframe_descriptors(*closer.vocabulary(), &copy, closer.direct_index_levels_up());
    EXPECT_EQ(copy.unified_descriptor.bow, map.keyframe(id)->unified_descriptor.bow) << id;
    const auto ranked = database.rank(database.descriptor_of(copy));
    ASSERT_FALSE(ranked.empty());
    EXPECT_EQ(ranked.front().keyframe, id);
  }
  // Forced (before --save-map): retrains on the 20 keyframes.
  EXPECT_TRUE(closer.adapt_vocabulary_if_due(true));
  EXPECT_EQ(closer.stats().adaptations.back().keyframes, 20u);
  EXPECT_FALSE(closer.adapt_vocabulary_if_due(true));
}

TEST(AdaptedVocabulary, ReweightingKeepsTheTree) {
  Map map;
  fill_map(&map, 10, 5);
  const Vocabulary base = other_vocabulary(10, 13);
  const auto images = keyframe_training_images(good_keyframes(map));
  ASSERT_EQ(images.size(), 20u);
  const Vocabulary reweighted = reweighted_vocabulary(base, images);
  ASSERT_EQ(reweighted.num_words(), base.num_words());
  const std::vector<double> idf = compute_idf_weights(base, images);
  for (uint32_t w = 0; w < base.num_words(); ++w) {
    EXPECT_EQ(reweighted.word_node(w), base.word_node(w));
    EXPECT_DOUBLE_EQ(reweighted.word_weight(w), idf[w]);
  }
}

}  // namespace
}  // namespace geoflow
