// LoopCloser on a monocular visual-only map of rendered keyframes: camera 0 of the room rig
// only, a first pass around the room, then a revisit whose poses and points drifted (4 deg,
// 36 cm) and shrank to 0.8 scale, as monocular odometry leaves them. With metric_scale false the
// closer verifies the loop with a Sim(3), measures the scale and removes the drift; the SE(3)
// path on the same map is run alongside for comparison.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "backend/sim3_algebra.h"
#include "features/orb/orb_frontend.h"
#include "geometry/umeyama.h"
#include "loop/loop_closer.h"
#include "loop/loop_scene.h"

namespace geoflow {
namespace {

constexpr int64_t kSecond = 1000000000;
constexpr double kRevisitScale = 0.8;

struct MonocularRoom {
  const test::FisheyeViews room{7};
  const OrbFrontend orb = test::make_orb();
  std::shared_ptr<const Vocabulary> vocabulary = std::make_shared<const Vocabulary>(test::test_vocabulary());
  std::shared_ptr<const Rig> rig;
  Map map;
  std::vector<test::PassPose> first, revisit;
  std::vector<KeyFrameId> a, b;

  MonocularRoom() {
    Rig mono;
    mono.add_camera(room.rig().camera(0));
    rig = std::make_shared<const Rig>(mono);
    constexpr int kMapped = 16;
    for (int i = 0; i < kMapped; ++i) {
      const double t = 2.0 * test::kPi * i / kMapped;
      first.push_back({test::body_pose(2.2 * std::cos(t), 1.3 * std::sin(t), 1.4, t + 0.5 * test::kPi), i * kSecond});
    }
    for (int i = 3; i <= 6; ++i) {
      const double t = 2.0 * test::kPi * i / kMapped;
      revisit.push_back({test::body_pose(2.1 * std::cos(t), 1.2 * std::sin(t), 1.45, t + 0.5 * test::kPi + 0.1),
                         (100 + i) * kSecond});
    }
    const SE3 drift(Eigen::AngleAxisd(4.0 * test::kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                    Eigen::Vector3d(0.3, -0.2, 0.0));
    a = test::add_pass(&map, room, orb, *vocabulary, first, SE3(), -1, 300);
    b = test::add_pass(&map, room, orb, *vocabulary, revisit, drift, -1, 400);
    map.keyframe(a.front())->fixed = true;
    // The drift is one jump between the passes, not spread along a trajectory: no odometry
    // between them, or the pose graph would bend the (exact) first pass to absorb it.
    map.keyframe(a.back())->next = kNoKeyFrame;
    map.keyframe(b.front())->previous = kNoKeyFrame;
    shrink_revisit();
    keep_camera_zero();
    map.set_rig(rig);
  }

  // The revisit's keyframes and the points they made scale by kRevisitScale about its first
  // keyframe: a monocular map's scale drift (the revisit stays self-consistent).
  void shrink_revisit() {
    const Eigen::Vector3d centre = map.keyframe(b.front())->T_w_b.translation();
    const Sim3Transform shrink{SE3(Eigen::Matrix3d::Identity(), (1.0 - kRevisitScale) * centre), kRevisitScale};
    for (KeyFrameId id : b) {
      KeyFrame* kf = map.keyframe(id);
      kf->T_w_b.translation() = shrink.apply(kf->T_w_b.translation());
    }
    for (MapPointId pid : map.point_ids()) {
      MapPoint* p = map.point(pid);
      if (p->observations.empty() || p->observations.front().keyframe < b.front()) continue;
      p->P_w = shrink.apply(p->P_w);
      map.update_point_statistics(pid);
    }
  }

  void keep_camera_zero() {
    for (KeyFrameId id : map.keyframe_ids()) {
      KeyFrame* kf = map.keyframe(id);
      for (std::size_t c = 1; c < kf->cameras.size(); ++c) {
        const std::vector<MapPointId> ids = kf->cameras[c].point_ids;
        for (std::size_t i = 0; i < ids.size(); ++i) {
          if (ids[i] != kNoMapPoint) map.erase_observation(ids[i], id, static_cast<int>(c), static_cast<int>(i));
        }
      }
      kf->cameras.resize(1);
    }
  }

  // RMSE of every keyframe's position after a Sim(3) alignment of all of them to the truth (the
  // scale of a monocular map is arbitrary).
  double aligned_rmse() const {
    std::vector<Eigen::Vector3d> est, gt;
    for (std::size_t j = 0; j < a.size(); ++j) {
      est.push_back(map.keyframe(a[j])->T_w_b.translation());
      gt.push_back(first[j].T_w_b.translation());
    }
    for (std::size_t j = 0; j < b.size(); ++j) {
      est.push_back(map.keyframe(b[j])->T_w_b.translation());
      gt.push_back(revisit[j].T_w_b.translation());
    }
    return align_umeyama(est, gt, true).rmse;
  }

  double revisit_error() const {
    double worst = 0.0;
    for (std::size_t j = 0; j < b.size(); ++j) {
      worst = std::max(worst, (map.keyframe(b[j])->T_w_b.translation() - revisit[j].T_w_b.translation()).norm());
    }
    return worst;
  }

  // Feeds both passes to a closer; returns the accepted query (or a default result).
  LoopQueryResult close(bool metric_scale, bool global_ba, LoopClosingStats* stats) {
    LoopCloserOptions options;
    options.metric_scale = metric_scale;
    options.global_ba = global_ba;
    options.min_keyframe_gap = 0;
    options.query.exclude_recent_ns = 50 * kSecond;  // the first pass's own opposite sides
    options.direct_index_levels_up = test::kDirectLevelsUp;
    options.global_ba_options.max_iterations = 20;
    options.global_ba_options.max_solver_time_s = 1e9;  // no wall-clock caps in tests
    options.verifier.ba.max_solver_time_s = 1e9;
    options.correction.pose_graph.max_solver_time_s = 1e9;
    options.verifier.sim3.seed = 9;
    options.verifier.pnp.seed = 9;
    LoopCloser closer(&map, vocabulary, orb, rig, options);
    for (KeyFrameId id : a) closer.process_keyframe(id, false);
    LoopQueryResult loop;
    for (KeyFrameId id : b) {
      const LoopQueryResult r = closer.process_keyframe(id, false);
      if (r.accepted) loop = r;
    }
    *stats = closer.stats();
    return loop;
  }
};

TEST(MonocularLoopCloser, ClosesAScaleDriftedRenderedRevisitInSim3) {
  // The loop correction alone (no global BA), Sim(3) and SE(3) paths on the same map.
  MonocularRoom sim3_map, se3_map;
  const double before = sim3_map.revisit_error(), before_aligned = sim3_map.aligned_rmse();
  LoopClosingStats stats, se3_stats;
  const LoopQueryResult loop = sim3_map.close(false, false, &stats);
  const LoopQueryResult se3_loop = se3_map.close(true, false, &se3_stats);
  ASSERT_TRUE(loop.accepted) << loop.verification.reason;
  ASSERT_TRUE(se3_loop.accepted) << se3_loop.verification.reason;
  EXPECT_EQ(stats.accepted, 1);
  const double after = sim3_map.revisit_error(), after_aligned = sim3_map.aligned_rmse();
  std::printf(
      "monocular revisit shrunk to %.2f: revisit error %.3f m (all keyframes Sim(3)-aligned %.3f m)\n"
      "  Sim(3) path: scale %.3f, %d Sim(3) inliers, %d final inliers, %.3f m (%.3f m); query %.1f ms, "
      "correction %.1f ms\n  SE(3) path: %d inliers, %.3f m (%.3f m)\n",
      kRevisitScale, before, before_aligned, loop.verification.scale, loop.verification.num_pnp_inliers,
      loop.verification.num_inliers, after, after_aligned, loop.query_ms, loop.correction_ms,
      se3_loop.verification.num_inliers, se3_map.revisit_error(), se3_map.aligned_rmse());
  EXPECT_GT(before, 0.5);
  EXPECT_NEAR(loop.verification.scale, 1.0 / kRevisitScale, 0.04 / kRevisitScale);
  EXPECT_EQ(se3_loop.verification.scale, 1.0);
  EXPECT_GT(loop.correction.points_fused + loop.correction.observations_added, 20);
  EXPECT_LT(after, 0.06);
  EXPECT_LT(after, 0.1 * before);
  EXPECT_LT(after_aligned, 0.02);
  EXPECT_LT(after, 0.3 * se3_map.revisit_error());  // SE(3) leaves the revisit shrunk
}

TEST(MonocularLoopCloser, GlobalBaAfterTheSim3Correction) {
  // Global BA after the Sim(3) correction keeps the revisit in place. (On this one-camera map
  // global BA alone, without any loop, already bends the first pass's far end by up to 20 cm,
  // so the whole-map RMSE after it says more about BA than about the loop.)
  MonocularRoom m;
  LoopClosingStats stats;
  const LoopQueryResult loop = m.close(false, true, &stats);
  ASSERT_TRUE(loop.accepted) << loop.verification.reason;
  std::printf("with global BA: revisit error %.3f m, all keyframes Sim(3)-aligned %.3f m; global BA %.1f ms\n",
              m.revisit_error(), m.aligned_rmse(), loop.global_ba_ms);
  EXPECT_GT(loop.global_ba.ba.num_used, 0);
  EXPECT_LT(m.revisit_error(), 0.05);
}

}  // namespace
}  // namespace geoflow
