// Place recognition and geometric verification on rendered room-rig3-fisheye keyframes: a
// revisit ranks first with the unified vector; with camera 0 black the unified query still finds
// the place while camera-0 retrieval cannot; verification accepts the true candidate (pose within
// 5 cm) and rejects a keyframe of another room; a frame relocalises against the map.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "common/error.h"
#include "loop/loop_consistency.h"
#include "loop/loop_verifier.h"
#include "loop/place_database.h"
#include "loop_scene.h"

namespace geoflow {
namespace {

using test::body_pose;
using test::kPi;
using test::PassPose;

constexpr int64_t kSecond = 1000000000;
constexpr int kMapped = 16;    // keyframes of the first pass, around the room
constexpr int kRevisited = 5;  // the revisit's last keyframe is at this one's place

// Pass A: 16 keyframes, 0.7 m apart on an ellipse through the room, looking along it.
PassPose mapped_pose(int i) {
  const double a = 2.0 * kPi * i / kMapped;
  return {body_pose(2.2 * std::cos(a), 1.3 * std::sin(a), 1.4, a + 0.5 * kPi), i * kSecond};
}
// The same place later: 15 cm towards the room centre, 5 cm higher, turned 10 deg.
PassPose revisit_pose(int i, int64_t t_ns) {
  const double a = 2.0 * kPi * i / kMapped;
  return {body_pose(2.05 * std::cos(a), 1.15 * std::sin(a), 1.45, a + 0.5 * kPi + 10.0 * kPi / 180.0), t_ns};
}

struct Scene {
  std::unique_ptr<Map> map;
  std::vector<KeyFrameId> mapped, revisit, other_room;
};

// Pass A, the revisit (keyframes at places 3, 4, 5 of A, 100 s later; camera `black` black, -1
// none) and three keyframes of another room placed 30 m away in the same map (distractors).
Scene build_scene(int black) {
  const test::FisheyeViews room(7), other(23);
  const OrbFrontend orb = test::make_orb();
  const Vocabulary& vocabulary = test::test_vocabulary();
  Scene s;
  s.map = std::make_unique<Map>();
  s.map->set_rig(std::make_shared<Rig>(room.rig()));
  std::vector<PassPose> a, b, c;
  for (int i = 0; i < kMapped; ++i) a.push_back(mapped_pose(i));
  for (int j = 0; j < 3; ++j) b.push_back(revisit_pose(kRevisited - 2 + j, (100 + j) * kSecond));
  for (int j = 0; j < 3; ++j) c.push_back({mapped_pose(2 * j).T_w_b, (200 + j) * kSecond});
  s.mapped = test::add_pass(s.map.get(), room, orb, vocabulary, a, SE3(), -1, 100);
  s.revisit = test::add_pass(s.map.get(), room, orb, vocabulary, b, SE3(), black, 200);
  s.other_room = test::add_pass(s.map.get(), other, orb, vocabulary, c,
                                SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(30.0, 0.0, 0.0)), -1, 300);
  return s;
}

const Scene& scene() {
  static const Scene* s = new Scene(build_scene(-1));
  return *s;
}
const Scene& scene_black_camera0() {
  static const Scene* s = new Scene(build_scene(0));
  return *s;
}

PlaceDatabase database(const Scene& s, PlaceRetrieval mode) {
  PlaceDatabase db(test::test_vocabulary().scoring(), mode);
  for (KeyFrameId id : s.map->keyframe_ids()) db.add(*s.map->keyframe(id));
  return db;
}

double position_error(const SE3& a, const SE3& b) { return (a.translation() - b.translation()).norm(); }

TEST(PlaceRecognition, SceneIsCovisibleWithinPassesOnly) {
  const Scene& s = scene();
  ASSERT_EQ(s.mapped.size(), static_cast<std::size_t>(kMapped));
  // Consecutive keyframes of a pass share points; passes share none.
  for (int i = 1; i < kMapped; ++i) {
    bool found = false;
    for (const auto& [id, shared] : s.map->covisible_keyframes(s.mapped[static_cast<std::size_t>(i)], 15))
      found = found || id == s.mapped[static_cast<std::size_t>(i - 1)];
    EXPECT_TRUE(found) << "mapped keyframe " << i;
  }
  for (const auto& [id, shared] : s.map->covisible_keyframes(s.revisit[2])) {
    EXPECT_TRUE(id == s.revisit[0] || id == s.revisit[1]) << id << " shares " << shared;
  }
  std::printf("scene: %zu keyframes, %zu points\n", s.map->num_keyframes(), s.map->num_points());
}

TEST(PlaceRecognition, RevisitRanksFirstWithTheUnifiedVector) {
  const Scene& s = scene();
  const PlaceDatabase db = database(s, PlaceRetrieval::kUnified);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<PlaceCandidate> cs = db.detect_loop_candidates(*s.map, s.revisit[2]);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(cs.empty());
  EXPECT_EQ(cs[0].keyframe, s.mapped[kRevisited]) << "score " << cs[0].score;
  for (const PlaceCandidate& c : cs) {
    EXPECT_NE(c.keyframe, s.revisit[0]);  // connected to the query: excluded
    EXPECT_NE(c.keyframe, s.revisit[1]);
  }
  // The raw ranking agrees: among the keyframes of other passes the true place scores best.
  const auto t1 = std::chrono::steady_clock::now();
  const auto ranked = db.rank(s.map->keyframe(s.revisit[2])->unified_descriptor);
  const double rank_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  double true_score = 0.0, best_other = 0.0;
  for (const PlaceCandidate& c : ranked) {
    if (c.keyframe == s.mapped[kRevisited])
      true_score = c.score;
    else if (c.keyframe < s.revisit[0] || c.keyframe > s.revisit[2])
      best_other = std::max(best_other, c.score);
  }
  EXPECT_GT(true_score, best_other);
  const auto ref = database(s, PlaceRetrieval::kReferenceCamera).detect_loop_candidates(*s.map, s.revisit[2]);
  std::printf(
      "unified: %zu candidates, best %lld (score %.3f, group %.3f), true %.3f vs best other %.3f; "
      "query %.2f ms (raw ranking %.2f ms) over %zu keyframes; camera 0 alone: best %lld\n",
      cs.size(), static_cast<long long>(cs[0].keyframe), cs[0].score, cs[0].group_score, true_score,
      best_other, ms, rank_ms, db.size(), ref.empty() ? -1LL : static_cast<long long>(ref[0].keyframe));
}

TEST(PlaceRecognition, BlackCameraZeroUnifiedStillFindsThePlaceReferenceCameraDoesNot) {
  const Scene& s = scene_black_camera0();
  ASSERT_TRUE(s.map->keyframe(s.revisit[2])->cameras[0].features.empty());
  const auto unified = database(s, PlaceRetrieval::kUnified).detect_loop_candidates(*s.map, s.revisit[2]);
  ASSERT_FALSE(unified.empty());
  EXPECT_EQ(unified[0].keyframe, s.mapped[kRevisited]);
  const auto reference =
      database(s, PlaceRetrieval::kReferenceCamera).detect_loop_candidates(*s.map, s.revisit[2]);
  EXPECT_TRUE(reference.empty() || reference[0].keyframe != s.mapped[kRevisited]);
  std::printf("camera 0 black: unified best %lld (score %.3f); reference camera: %zu candidates\n",
              static_cast<long long>(unified[0].keyframe), unified[0].score, reference.size());
}

TEST(PlaceRecognition, ConsecutiveRevisitKeyframesAreConsistent) {
  // The revisit's keyframes, queried in order, find places 3, 4, 5 of the first pass: one area,
  // so the consistency check accepts it at the third query and not before.
  const Scene& s = scene();
  const PlaceDatabase db = database(s, PlaceRetrieval::kUnified);
  PlaceQueryOptions o;
  o.exclude_recent_ns = 10 * kSecond;
  LoopConsistency consistency(3);
  for (int j = 0; j < 3; ++j) {
    const auto cs = db.detect_loop_candidates(*s.map, s.revisit[static_cast<std::size_t>(j)], o);
    ASSERT_FALSE(cs.empty()) << "revisit keyframe " << j;
    EXPECT_EQ(cs[0].keyframe, s.mapped[static_cast<std::size_t>(kRevisited - 2 + j)]) << "revisit keyframe " << j;
    const auto accepted = consistency.update(*s.map, cs);
    if (j < 2) {
      EXPECT_TRUE(accepted.empty()) << j;
    } else {
      ASSERT_FALSE(accepted.empty());
      EXPECT_EQ(accepted[0].keyframe, s.mapped[kRevisited]);
    }
  }
  // The other room's keyframes never reach the check.
  for (KeyFrameId id : s.other_room) {
    for (const PlaceCandidate& c : db.detect_loop_candidates(*s.map, id, o)) {
      EXPECT_TRUE(std::find(s.other_room.begin(), s.other_room.end(), c.keyframe) == s.other_room.end());
    }
  }
}

TEST(LoopVerification, AcceptsTheTrueCandidateAndRejectsAnotherRoom) {
  const Scene& s = scene();
  const OrbFrontend orb = test::make_orb();
  const LoopVerifier verifier(orb, *s.map->rig());
  const SE3 truth = revisit_pose(kRevisited, 0).T_w_b;

  const LoopVerification ok = verifier.verify_keyframe(*s.map, s.revisit[2], s.mapped[kRevisited]);
  EXPECT_TRUE(ok.accepted) << ok.reason;
  EXPECT_GE(ok.num_inliers, verifier.options().min_inliers);
  EXPECT_LT(position_error(ok.T_w_b, truth), 0.05);
  EXPECT_LT(Eigen::AngleAxisd(ok.T_w_b.rotation().transpose() * truth.rotation()).angle(), 1.0 * kPi / 180.0);
  ASSERT_EQ(ok.inliers_per_camera.size(), 3u);
  int sum = 0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(ok.inliers_per_camera[static_cast<std::size_t>(k)], 0) << "camera " << k;
    sum += ok.inliers_per_camera[static_cast<std::size_t>(k)];
  }
  EXPECT_EQ(sum, ok.num_inliers);
  EXPECT_EQ(ok.matches.size(), static_cast<std::size_t>(ok.num_inliers));
  // Every reported match is consistent with the true pose (the points are ground truth).
  int close = 0;
  for (const PointMatch& m : ok.matches) {
    Eigen::Vector2d uv;
    const KeyFrameCamera& cam = s.map->keyframe(s.revisit[2])->cameras[static_cast<std::size_t>(m.camera)];
    if (s.map->rig()->project(static_cast<std::size_t>(m.camera), truth, s.map->point(m.point)->P_w, &uv) &&
        (uv - cam.features.keypoints[static_cast<std::size_t>(m.keypoint)].uv.cast<double>()).norm() < 4.0)
      ++close;
  }
  EXPECT_GT(close, static_cast<int>(0.9 * ok.num_inliers));
  std::printf(
      "true candidate: %d descriptor matches, %d PnP inliers, +%d by projection, %d inliers "
      "(%d/%d/%d), error %.1f mm, %.1f ms\n",
      ok.num_descriptor_matches, ok.num_pnp_inliers, ok.num_projection_matches, ok.num_inliers,
      ok.inliers_per_camera[0], ok.inliers_per_camera[1], ok.inliers_per_camera[2],
      1e3 * position_error(ok.T_w_b, truth), 1e3 * ok.seconds);

  const LoopVerification wrong = verifier.verify_keyframe(*s.map, s.revisit[2], s.other_room[1]);
  EXPECT_FALSE(wrong.accepted);
  EXPECT_FALSE(wrong.reason.empty());
  std::printf("other room: rejected (%s), %d descriptor matches, %.1f ms\n", wrong.reason.c_str(),
              wrong.num_descriptor_matches, 1e3 * wrong.seconds);
  // Without the descriptor-match gate the geometric stages reject it too.
  LoopVerifierOptions no_gate;
  no_gate.min_bow_matches = 0;
  const LoopVerifier ungated(orb, *s.map->rig(), no_gate);
  const LoopVerification wrong2 = ungated.verify_keyframe(*s.map, s.revisit[2], s.other_room[1]);
  EXPECT_FALSE(wrong2.accepted);
  EXPECT_LT(wrong2.num_inliers, no_gate.min_inliers);
  // The far side of the same room (ground-truth points, but seen from ~4 m away and turned
  // ~180 deg): informational only.
  const LoopVerification far =
      verifier.verify_keyframe(*s.map, s.revisit[2], s.mapped[(kRevisited + 8) % kMapped]);
  std::printf("far side of the room: %s (%s), %d descriptor matches, %d inliers\n",
              far.accepted ? "accepted" : "rejected", far.reason.c_str(), far.num_descriptor_matches,
              far.num_inliers);
  if (far.accepted) {
    EXPECT_LT(position_error(far.T_w_b, truth), 0.05);
  }
}

TEST(LoopVerification, BlackCameraZeroIsVerifiedWithTheOtherCameras) {
  const Scene& s = scene_black_camera0();
  const OrbFrontend orb = test::make_orb();
  const LoopVerifier verifier(orb, *s.map->rig());
  const LoopVerification ok = verifier.verify_keyframe(*s.map, s.revisit[2], s.mapped[kRevisited]);
  EXPECT_TRUE(ok.accepted) << ok.reason;
  EXPECT_EQ(ok.inliers_per_camera[0], 0);
  EXPECT_LT(position_error(ok.T_w_b, revisit_pose(kRevisited, 0).T_w_b), 0.05);
}

TEST(Relocalization, FrameFindsAndVerifiesItsPlace) {
  const Scene& s = scene();
  const test::FisheyeViews room(7);
  const OrbFrontend orb = test::make_orb();
  // A frame near mapped keyframe 10, not in the map.
  const double a = 2.0 * kPi * 10 / kMapped;
  const SE3 truth = body_pose(2.3 * std::cos(a), 1.4 * std::sin(a), 1.35, a + 0.5 * kPi - 8.0 * kPi / 180.0);
  std::vector<FeatureSet> cameras = test::extract_views(room, orb, truth, -1, 900);
  const GlobalDescriptor unified =
      transform_and_unify(test::test_vocabulary(), &cameras, test::kDirectLevelsUp);
  const PlaceDatabase db = database(s, PlaceRetrieval::kUnified);
  const auto cs = db.relocalization_candidates(*s.map, db.query_descriptor(cameras, unified));
  ASSERT_FALSE(cs.empty());
  EXPECT_EQ(cs[0].keyframe, s.mapped[10]);
  const LoopVerifier verifier(orb, *s.map->rig());
  const LoopVerification v = verifier.verify_frame(*s.map, cameras, cs[0].keyframe);
  EXPECT_TRUE(v.accepted) << v.reason;
  EXPECT_LT(position_error(v.T_w_b, truth), 0.05);
  std::printf("relocalization: %zu candidates, %d inliers, error %.1f mm, %.1f ms\n", cs.size(),
              v.num_inliers, 1e3 * position_error(v.T_w_b, truth), 1e3 * v.seconds);
  // A frame whose cameras were never transformed is refused.
  std::vector<FeatureSet> raw = test::extract_views(room, orb, truth, -1, 900);
  EXPECT_THROW(verifier.verify_frame(*s.map, raw, cs[0].keyframe), Error);
}

}  // namespace
}  // namespace geoflow
