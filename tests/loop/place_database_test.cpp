// The place database on a hand-made map: raw ranking, ORB-SLAM's loop-candidate rules (the
// query's connected keyframes and recent ones excluded, the neighbour score bar, the shared-word
// filter, cumulative covisibility scoring), relocalization candidates, the reference-camera
// mode, dense vectors, and the consistency check over consecutive queries.
#include "loop/place_database.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <memory>
#include <random>
#include <vector>

#include "common/error.h"
#include "loop/loop_consistency.h"

namespace geoflow {
namespace {

constexpr int64_t kSecond = 1000000000;

// Keyframes 0..7 (t = id seconds) in three covisibility groups of 20 shared points each:
// {0, 1, 2}, {3, 4} and {5, 6, 7}; keyframe 7 is the query. Unified vectors (L1):
//   query q = {1..4: 0.25}
//   0: {1, 2, 3, 9}   -> 0.75, 3 shared words     1: {1, 2, 10, 11} -> 0.5, 2 words
//   2: {1, 2, 3, 12}  -> 0.75, 3 words            3: {1: .3, 2: .25, 3: .25, 4: .2} -> 0.95, 4
//   4: {1: .25, 13: .75} -> 0.25, 1 word          5: q -> 1.0     6: `k6` (a parameter)
class PlaceMap {
 public:
  explicit PlaceMap(const BowVector& k6) {
    std::mt19937_64 rng(1);
    const BowVector q = {{1, 0.25}, {2, 0.25}, {3, 0.25}, {4, 0.25}};
    const std::vector<BowVector> vectors = {{{1, 0.25}, {2, 0.25}, {3, 0.25}, {9, 0.25}},
                                            {{1, 0.25}, {2, 0.25}, {10, 0.25}, {11, 0.25}},
                                            {{1, 0.25}, {2, 0.25}, {3, 0.25}, {12, 0.25}},
                                            {{1, 0.3}, {2, 0.25}, {3, 0.25}, {4, 0.2}},
                                            {{1, 0.25}, {13, 0.75}},
                                            q,
                                            k6,
                                            q};
    const std::vector<int> group = {0, 0, 0, 1, 1, 2, 2, 2};
    std::vector<std::vector<MapPointId>> points(3);
    for (int g = 0; g < 3; ++g) {
      for (int i = 0; i < 20; ++i) {
        auto p = std::make_unique<MapPoint>();
        p->P_w = Eigen::Vector3d(g, i, 1.0);
        points[static_cast<std::size_t>(g)].push_back(map.add_point(std::move(p)));
      }
    }
    std::uniform_int_distribution<int> byte(0, 255);
    for (std::size_t k = 0; k < vectors.size(); ++k) {
      auto kf = std::make_unique<KeyFrame>();
      kf->t_ns = static_cast<int64_t>(k) * kSecond;
      kf->cameras.resize(2);
      KeyFrameCamera& cam = kf->cameras[0];
      cam.features.keypoints.resize(20);
      cam.features.descriptors = cv::Mat(20, 32, CV_8U);
      for (int r = 0; r < 20; ++r)
        for (int c = 0; c < 32; ++c)
          cam.features.descriptors.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(rng));
      cam.resize_associations();
      cam.point_ids = points[static_cast<std::size_t>(group[k])];
      kf->unified_descriptor.bow = vectors[k];
      // Camera 0's own vector (for the reference-camera mode): word 100 + group, and nothing for
      // keyframe 3 (camera 0 black there).
      if (k != 3) cam.features.global.bow = {{static_cast<uint32_t>(100 + group[k]), 1.0}};
      ids.push_back(map.add_keyframe(std::move(kf)));
    }
  }
  Map map;
  std::vector<KeyFrameId> ids;
};

std::vector<KeyFrameId> keyframes_of(const std::vector<PlaceCandidate>& cs) {
  std::vector<KeyFrameId> out;
  for (const PlaceCandidate& c : cs) out.push_back(c.keyframe);
  return out;
}

PlaceQueryOptions options() {
  PlaceQueryOptions o;
  o.min_common_words_ratio = 0.5;  // keeps keyframes sharing more than 2 of the best's 4 words
  return o;
}

Eigen::VectorXf dense_vector(std::initializer_list<float> values) {
  Eigen::VectorXf v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (float x : values) v[i++] = x;
  return v;
}

TEST(PlaceDatabase, RankOrdersByScore) {
  PlaceMap m({{1, 0.25}, {2, 0.25}, {3, 0.25}, {14, 0.25}});
  PlaceDatabase db(BowScoring::kL1);
  for (KeyFrameId id : m.ids) db.add(*m.map.keyframe(id));
  EXPECT_EQ(db.size(), 8u);
  const auto ranked = db.rank(m.map.keyframe(7)->unified_descriptor);
  ASSERT_EQ(ranked.size(), 8u);
  EXPECT_EQ(ranked[0].keyframe, 5);  // identical vectors: 5 and 7, ties by id
  EXPECT_DOUBLE_EQ(ranked[0].score, 1.0);
  EXPECT_EQ(ranked[1].keyframe, 7);
  EXPECT_EQ(ranked[2].keyframe, 3);
  EXPECT_NEAR(ranked[2].score, 0.95, 1e-12);
  EXPECT_EQ(ranked[2].shared_words, 4);
  EXPECT_EQ(ranked.back().keyframe, 4);
  EXPECT_NEAR(ranked.back().score, 0.25, 1e-12);
  db.erase(5);
  EXPECT_FALSE(db.contains(5));
  EXPECT_EQ(db.rank(m.map.keyframe(7)->unified_descriptor)[0].keyframe, 7);
}

TEST(PlaceDatabase, CulledKeyframesLeaveTheDatabase) {
  PlaceMap m(BowVector{{20, 1.0}});
  PlaceDatabase db;
  for (KeyFrameId id : m.ids) db.add(*m.map.keyframe(id));
  EXPECT_EQ(db.erase_culled(m.map), 0u);
  ASSERT_TRUE(m.map.erase_keyframe(m.ids[3]));
  EXPECT_EQ(db.erase_culled(m.map), 1u);
  EXPECT_FALSE(db.contains(m.ids[3]));
  EXPECT_EQ(db.size(), m.ids.size() - 1);
  const BowVector q = {{1, 0.25}, {2, 0.25}, {3, 0.25}, {4, 0.25}};
  GlobalDescriptor query;
  query.bow = q;
  for (const PlaceCandidate& c : db.rank(query)) EXPECT_NE(c.keyframe, m.ids[3]);
  EXPECT_EQ(db.erase_culled(m.map), 0u);
}

TEST(PlaceDatabase, CumulativeScoringPrefersTheBetterGroupOverTheBestSingleKeyframe) {
  PlaceMap m({{1, 0.25}, {2, 0.25}, {3, 0.25}, {14, 0.25}});  // keyframe 6 scores 0.75
  PlaceDatabase db(BowScoring::kL1);
  for (KeyFrameId id : m.ids) db.add(*m.map.keyframe(id));
  // Excluded: 5, 6 (connected to 7) and 7. Bar: min(1.0, 0.75) = 0.75. Scored (> 2 shared
  // words): 0, 2, 3. Groups: 0 -> 0.75 + 0.75 (2) = 1.5, best 0; 2 -> 1.5, best 2; 3 -> 0.95
  // (4 is not scored). Kept: above 0.75 * 1.5.
  const auto cs = db.detect_loop_candidates(m.map, 7, options());
  EXPECT_EQ(keyframes_of(cs), (std::vector<KeyFrameId>{0, 2}));
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_NEAR(cs[0].group_score, 1.5, 1e-12);
  EXPECT_NEAR(cs[0].score, 0.75, 1e-12);
  EXPECT_EQ(cs[0].shared_words, 3);
  // With ORB-SLAM's 0.8 word ratio only keyframe 3 (4 words) is scored.
  EXPECT_EQ(keyframes_of(db.detect_loop_candidates(m.map, 7)), (std::vector<KeyFrameId>{3}));
}

TEST(PlaceDatabase, NeighbourScoreBarAndRecentKeyframesExclude) {
  // Keyframe 6 now scores 0.8: the bar rises above keyframes 0 and 2.
  PlaceMap m({{1, 0.25}, {2, 0.25}, {3, 0.25}, {4, 0.05}, {14, 0.2}});
  PlaceDatabase db(BowScoring::kL1);
  for (KeyFrameId id : m.ids) db.add(*m.map.keyframe(id));
  EXPECT_EQ(keyframes_of(db.detect_loop_candidates(m.map, 7, options())), (std::vector<KeyFrameId>{3}));
  PlaceQueryOptions no_bar = options();
  no_bar.use_neighbour_score_bar = false;
  EXPECT_EQ(keyframes_of(db.detect_loop_candidates(m.map, 7, no_bar)), (std::vector<KeyFrameId>{0, 2}));
  // Keyframes within 4.5 s of the query (t = 7 s): 3..6 excluded. Without the bar and with
  // ORB-SLAM's word ratio, keyframe 3 wins unless it is excluded.
  PlaceQueryOptions recent;
  recent.use_neighbour_score_bar = false;
  EXPECT_EQ(keyframes_of(db.detect_loop_candidates(m.map, 7, recent)), (std::vector<KeyFrameId>{3}));
  recent.exclude_recent_ns = 4 * kSecond + kSecond / 2;
  EXPECT_EQ(keyframes_of(db.detect_loop_candidates(m.map, 7, recent)), (std::vector<KeyFrameId>{0, 2}));
  EXPECT_THROW(db.detect_loop_candidates(m.map, 99), Error);
}

TEST(PlaceDatabase, RelocalizationCandidatesHaveNoExclusions) {
  PlaceMap m({{1, 0.25}, {2, 0.25}, {3, 0.25}, {14, 0.25}});
  PlaceDatabase db(BowScoring::kL1);
  for (KeyFrameId id : m.ids) {
    if (id != 7) db.add(*m.map.keyframe(id));
  }
  // Groups: 5 -> 1.0 + 0.75 (6) = 1.75 (7 is not in the database), 6 -> the same, best 5;
  // 0 and 2 -> 1.5 > 0.75 * 1.75; 3 -> 0.95 dropped.
  const auto cs = db.relocalization_candidates(m.map, m.map.keyframe(7)->unified_descriptor, options());
  EXPECT_EQ(keyframes_of(cs), (std::vector<KeyFrameId>{5, 0, 2}));
  EXPECT_NEAR(cs[0].group_score, 1.75, 1e-12);
  PlaceQueryOptions one = options();
  one.max_candidates = 1;
  EXPECT_EQ(db.relocalization_candidates(m.map, m.map.keyframe(7)->unified_descriptor, one).size(), 1u);
  // A keyframe culled from the map is never returned.
  ASSERT_TRUE(m.map.erase_keyframe(5));
  for (const PlaceCandidate& c :
       db.relocalization_candidates(m.map, m.map.keyframe(7)->unified_descriptor, options()))
    EXPECT_NE(c.keyframe, 5);
}

TEST(PlaceDatabase, ReferenceCameraModeUsesCameraZeroOnly) {
  PlaceMap m({{1, 0.25}, {2, 0.25}, {3, 0.25}, {14, 0.25}});
  PlaceDatabase db(BowScoring::kL1, PlaceRetrieval::kReferenceCamera);
  for (KeyFrameId id : m.ids) db.add(*m.map.keyframe(id));
  EXPECT_EQ(db.size(), 7u);  // keyframe 3's camera 0 is black: not stored
  EXPECT_FALSE(db.contains(3));
  // Query with camera 0's vector of group 1 (word 101): only keyframe 4 holds it.
  std::vector<FeatureSet> cameras(2);
  cameras[0].global.bow = {{101, 1.0}};
  const GlobalDescriptor unified = m.map.keyframe(7)->unified_descriptor;
  const GlobalDescriptor q = db.query_descriptor(cameras, unified);
  EXPECT_EQ(q.bow, cameras[0].global.bow);
  EXPECT_EQ(keyframes_of(db.relocalization_candidates(m.map, q)), (std::vector<KeyFrameId>{4}));
  // A black reference camera retrieves nothing.
  cameras[0].global.clear();
  EXPECT_TRUE(db.relocalization_candidates(m.map, db.query_descriptor(cameras, unified)).empty());
  PlaceDatabase unified_db(BowScoring::kL1);
  EXPECT_EQ(unified_db.query_descriptor(cameras, unified).bow, unified.bow);
}

TEST(PlaceDatabase, DenseVectorsRankByDotProduct) {
  Map map;
  PlaceDatabase db(BowScoring::kL1);
  const std::vector<Eigen::VectorXf> v = {dense_vector({1, 0, 0}), dense_vector({0.8f, 0.6f, 0}),
                                          dense_vector({0, 0, 1})};
  for (const Eigen::VectorXf& x : v) {
    auto kf = std::make_unique<KeyFrame>();
    kf->unified_descriptor.dense = x;
    const KeyFrameId id = map.add_keyframe(std::move(kf));
    db.add(*map.keyframe(id));
  }
  GlobalDescriptor q;
  q.dense = dense_vector({0.6f, 0.8f, 0.0f});
  const auto ranked = db.rank(q);
  ASSERT_EQ(ranked.size(), 3u);
  EXPECT_EQ(ranked[0].keyframe, 1);
  EXPECT_NEAR(ranked[0].score, 0.96, 1e-6);
  EXPECT_EQ(ranked[1].keyframe, 0);
  EXPECT_NEAR(ranked[2].score, 0.0, 1e-6);
  // No covisibility: every keyframe is its own group; kept above 0.75 x 0.96.
  EXPECT_EQ(keyframes_of(db.relocalization_candidates(map, q)), (std::vector<KeyFrameId>{1}));
  // Mixing forms or lengths is refused.
  auto sparse_kf = std::make_unique<KeyFrame>();
  sparse_kf->unified_descriptor.bow = {{1, 1.0}};
  EXPECT_THROW(db.add(*sparse_kf), Error);
  auto short_kf = std::make_unique<KeyFrame>();
  short_kf->unified_descriptor.dense = dense_vector({1, 0});
  EXPECT_THROW(db.add(*short_kf), Error);
}

TEST(LoopConsistency, AcceptsAfterConsecutiveQueriesInTheSameArea) {
  PlaceMap m({{1, 0.25}, {2, 0.25}, {3, 0.25}, {14, 0.25}});
  LoopConsistency consistency(3);
  auto c = [](KeyFrameId id) { return std::vector<PlaceCandidate>{PlaceCandidate{id, 0.5, 0.5, 1}}; };
  EXPECT_TRUE(consistency.update(m.map, c(0)).empty());
  EXPECT_TRUE(consistency.update(m.map, c(2)).empty());   // same group {0, 1, 2}: count 2
  const auto accepted = consistency.update(m.map, c(1));  // count 3
  ASSERT_EQ(accepted.size(), 1u);
  EXPECT_EQ(accepted[0].keyframe, 1);
  // Still consistent: proposed again (the verification of the first may have failed).
  EXPECT_EQ(consistency.update(m.map, c(0)).size(), 1u);
  // Another area restarts the count; an empty query clears the history.
  EXPECT_TRUE(consistency.update(m.map, c(3)).empty());
  EXPECT_TRUE(consistency.update(m.map, c(4)).empty());
  EXPECT_TRUE(consistency.update(m.map, {}).empty());
  EXPECT_TRUE(consistency.update(m.map, c(3)).empty());
  EXPECT_TRUE(consistency.update(m.map, c(4)).empty());
  EXPECT_EQ(consistency.update(m.map, c(3)).size(), 1u);
  EXPECT_THROW(LoopConsistency(0), Error);
}

}  // namespace
}  // namespace geoflow
