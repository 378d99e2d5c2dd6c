// Loop correction on a hand-made map: a ring of keyframes whose odometry drifted in yaw and
// position, closed by a verified pose of the last keyframe next to the first; after the pose
// graph the keyframes are back near the truth, points followed their keyframes and the verifier's
// matches were fused. Also the global BA of a map and LoopCloser's input checks.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "loop/loop_closer.h"
#include "loop/loop_correction.h"
#include "loop/loop_global_ba.h"
#include "loop/loop_scene.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

SE3 yaw_pose(double yaw, const Eigen::Vector3d& t, double roll = 0.0) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return SE3(R, t);
}

// A ring of n keyframes (radius r) with true and drifted poses; each keyframe makes
// points_per_kf points in front of camera 0, seen by it and the next two keyframes.
struct DriftedRing {
  Rig rig = make_rig3_fisheye();
  Map map;
  std::vector<KeyFrameId> ids;
  std::vector<SE3> truth;
  std::vector<MapPointId> points;
  std::vector<Eigen::Vector3d> points_truth;

  DriftedRing(int n, double radius, double yaw_drift_per_kf, double scale_drift, int points_per_kf) {
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * kPi * i / n;
      // Looking along the ring's tangent, with a little roll that the 4-DoF graph must keep.
      truth.push_back(yaw_pose(a + kPi / 2, Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), 1.5),
                               0.05 * std::sin(3 * a)));
    }
    // Drifted odometry: every step's relative pose with a yaw error and a stretched translation.
    std::vector<SE3> est = {truth[0]};
    for (int i = 1; i < n; ++i) {
      SE3 rel = truth[static_cast<std::size_t>(i - 1)].inverse() * truth[static_cast<std::size_t>(i)];
      rel.translation() *= 1.0 + scale_drift;
      SE3 step = est.back() * rel;
      // The yaw error about world z keeps roll and pitch (what a VI map drifts in).
      const SE3 yaw = yaw_pose(yaw_drift_per_kf, Eigen::Vector3d::Zero());
      step = SE3(yaw.rotation() * step.rotation(), step.translation());
      est.push_back(step);
    }
    const int per_camera = points_per_kf * 3;  // keypoints for own and two previous keyframes' points
    for (int i = 0; i < n; ++i) {
      auto kf = std::make_unique<KeyFrame>();
      kf->t_ns = static_cast<int64_t>(i) * 500000000;
      kf->T_w_b = est[static_cast<std::size_t>(i)];
      kf->v_w = kf->T_w_b.rotation() * Eigen::Vector3d(1.0, 0.0, 0.0);
      kf->fixed = i == 0;
      kf->cameras.resize(rig.size());
      for (KeyFrameCamera& cam : kf->cameras) {
        cam.features.keypoints.resize(static_cast<std::size_t>(per_camera));
        for (int j = 0; j < per_camera; ++j) {
          cam.features.keypoints[static_cast<std::size_t>(j)].uv = Eigen::Vector2f(10.0f + j, 20.0f);
        }
        cam.features.descriptors = cv::Mat::zeros(per_camera, 32, CV_8U);
        cam.resize_associations();
      }
      ids.push_back(map.add_keyframe(std::move(kf)));
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < points_per_kf; ++j) {
        // A point 2-4 m ahead of the body at truth, expressed in the keyframe, placed by the
        // drifted pose (as triangulation from the drifted keyframes would).
        const Eigen::Vector3d p_b(2.0 + 0.1 * j, -1.0 + 0.2 * (j % 10), -0.5 + 0.1 * (j % 7));
        auto p = std::make_unique<MapPoint>();
        p->P_w = est[static_cast<std::size_t>(i)] * p_b;
        p->first_keyframe = ids[static_cast<std::size_t>(i)];
        const MapPointId pid = map.add_point(std::move(p));
        for (int d = 0; d < 3 && i + d < n; ++d) {
          map.add_observation(pid, ids[static_cast<std::size_t>(i + d)], 0, d * points_per_kf + j);
        }
        points.push_back(pid);
        points_truth.push_back(truth[static_cast<std::size_t>(i)] * p_b);
      }
    }
  }

  double max_keyframe_error() const {
    double worst = 0.0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      worst = std::max(worst, (map.keyframe(ids[i])->T_w_b.translation() - truth[i].translation()).norm());
    }
    return worst;
  }
  double max_point_error() const {
    double worst = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const MapPoint* p = map.point(points[i]);
      if (p != nullptr && !p->bad) worst = std::max(worst, (p->P_w - points_truth[i]).norm());
    }
    return worst;
  }
};

TEST(LoopCorrection, FourDofPoseGraphUndoesYawAndScaleDrift) {
  DriftedRing ring(40, 5.0, 0.004, 0.003, 10);
  const double kf_error_before = ring.max_keyframe_error();
  const double point_error_before = ring.max_point_error();
  EXPECT_GT(kf_error_before, 0.5);  // the drift is real: half a metre or more at the far side

  LoopConstraint loop;
  loop.query = ring.ids.back();
  loop.candidate = ring.ids.front();
  loop.T_w_query = ring.truth.back();  // what verification against the first keyframe gives
  // Fusion: the query's keypoint 0 of camera 0 (its own point from keyframe n-3) is the first
  // keyframe's point 0; keypoint 5 of camera 1 has no point yet and gets the first's point 1.
  const MapPointId own = ring.map.keyframe(loop.query)->cameras[0].point_ids[0];
  ASSERT_NE(own, kNoMapPoint);
  loop.matches = {{0, 0, ring.points[0]}, {1, 5, ring.points[1]}};

  LoopCorrectionOptions options;
  options.four_dof = true;
  options.covisibility_edge_min_shared = 15;
  const Eigen::Matrix3d R_query_before = ring.map.keyframe(loop.query)->T_w_b.rotation();
  const LoopCorrectionReport report = correct_loop(&ring.map, loop, options);
  ASSERT_TRUE(report.applied);
  EXPECT_EQ(report.keyframes, 40);
  EXPECT_GE(report.odometry_edges, 39);
  EXPECT_GE(report.loop_edges, 1);
  EXPECT_EQ(report.neighbourhood, 2);  // the query and the predecessor sharing 20 points
  EXPECT_GT(report.query_correction_m, 0.1);

  const double kf_error_after = ring.max_keyframe_error();
  const double point_error_after = ring.max_point_error();
  std::printf("keyframe error %.3f -> %.3f m, point error %.3f -> %.3f m, pose graph %.1f ms\n", kf_error_before,
              kf_error_after, point_error_before, point_error_after, report.pose_graph.solve_time_s * 1e3);
  // Identity information spreads the residual over the ring: 78 -> 5 cm here.
  EXPECT_LT(kf_error_after, 0.08);
  EXPECT_LT(kf_error_after, 0.1 * kf_error_before);
  EXPECT_LT(point_error_after, 0.08);
  EXPECT_EQ(report.points_moved, static_cast<int>(ring.map.num_points()) + 1);  // one fused away
  // The first keyframe (fixed) did not move; roll and pitch were kept: only yaw changed.
  EXPECT_LT((ring.map.keyframe(ring.ids[0])->T_w_b.translation() - ring.truth[0].translation()).norm(), 1e-12);
  const Eigen::Matrix3d dR = ring.map.keyframe(loop.query)->T_w_b.rotation() * R_query_before.transpose();
  EXPECT_NEAR(dR(2, 2), 1.0, 1e-9);  // a rotation about world z
  // Velocities turned with their keyframes.
  const KeyFrame& q = *ring.map.keyframe(loop.query);
  EXPECT_LT((q.v_w - q.T_w_b.rotation() * Eigen::Vector3d(1.0, 0.0, 0.0)).norm(), 1e-9);

  // Fusion.
  EXPECT_EQ(report.points_fused, 1);
  EXPECT_EQ(report.observations_added, 1);
  EXPECT_TRUE(ring.map.point(own)->bad);
  EXPECT_EQ(q.cameras[0].point_ids[0], ring.points[0]);
  EXPECT_EQ(q.cameras[1].point_ids[5], ring.points[1]);
  // The first keyframe and the query are covisible now.
  bool covisible = false;
  for (const auto& [id, shared] : ring.map.covisible_keyframes(loop.candidate)) covisible |= id == loop.query;
  EXPECT_TRUE(covisible);
}

TEST(LoopCorrection, SixDofForVisualOnlyMaps) {
  DriftedRing ring(30, 4.0, 0.005, -0.003, 8);
  LoopConstraint loop;
  loop.query = ring.ids.back();
  loop.candidate = ring.ids.front();
  loop.T_w_query = ring.truth.back();
  LoopCorrectionOptions options;
  options.four_dof = false;
  options.covisibility_edge_min_shared = 10;
  const double before = ring.max_keyframe_error();
  const LoopCorrectionReport report = correct_loop(&ring.map, loop, options);
  ASSERT_TRUE(report.applied);
  std::printf("6-DoF: keyframe error %.3f -> %.3f m\n", before, ring.max_keyframe_error());
  EXPECT_GT(before, 0.3);
  EXPECT_LT(ring.max_keyframe_error(), 0.05);
  EXPECT_LT(ring.max_point_error(), 0.08);
}

TEST(LoopCorrection, UnknownKeyframesLeaveTheMapAlone) {
  DriftedRing ring(5, 2.0, 0.01, 0.0, 3);
  LoopConstraint loop;
  loop.query = 99;
  loop.candidate = ring.ids.front();
  const SE3 before = ring.map.keyframe(ring.ids[2])->T_w_b;
  EXPECT_FALSE(correct_loop(&ring.map, loop).applied);
  loop.query = ring.ids.back();
  loop.candidate = 77;
  EXPECT_FALSE(correct_loop(&ring.map, loop).applied);
  EXPECT_EQ(ring.map.keyframe(ring.ids[2])->T_w_b.translation(), before.translation());
  loop.candidate = ring.ids.front();
  loop.T_w_query = ring.truth.back();
  loop.matches = {{0, 1000, ring.points[0]}};
  EXPECT_THROW(correct_loop(&ring.map, loop), Error);
  EXPECT_THROW(correct_loop(nullptr, loop), Error);
}

// Keyframes of the rig at `poses` (those before free_from fixed), and 30 points seen by all with
// exact pixels, placed `point_offset` off their truth.
struct KeyframeMap {
  Map map;
  std::vector<KeyFrameId> ids;
  std::vector<MapPointId> pids;
  std::vector<Eigen::Vector3d> truth;
};

void make_keyframe_map(const Rig& rig, const std::vector<SE3>& poses, std::size_t free_from,
                       const Eigen::Vector3d& point_offset, KeyframeMap* out) {
  for (int i = 0; i < 30; ++i) out->truth.emplace_back(3.0 + 0.1 * (i % 5), -1.0 + 0.07 * i, 1.0 + 0.05 * (i % 9));
  for (const SE3& T : poses) {
    auto kf = std::make_unique<KeyFrame>();
    kf->T_w_b = T;
    kf->fixed = out->ids.size() < free_from;
    kf->cameras.resize(rig.size());
    for (const Eigen::Vector3d& P : out->truth) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(rig.project(0, T, P, &uv));
      Keypoint kp;
      kp.uv = uv.cast<float>();
      kf->cameras[0].features.keypoints.push_back(kp);
    }
    kf->cameras[0].features.descriptors = cv::Mat::zeros(static_cast<int>(out->truth.size()), 32, CV_8U);
    for (KeyFrameCamera& c : kf->cameras) c.resize_associations();
    if (!out->ids.empty()) kf->previous = out->ids.back();
    out->ids.push_back(out->map.add_keyframe(std::move(kf)));
  }
  for (std::size_t i = 0; i < out->truth.size(); ++i) {
    auto p = std::make_unique<MapPoint>();
    p->P_w = out->truth[i] + point_offset;
    p->first_keyframe = out->ids[0];
    const MapPointId pid = out->map.add_point(std::move(p));
    for (KeyFrameId id : out->ids) out->map.add_observation(pid, id, 0, static_cast<int>(i));
    out->pids.push_back(pid);
  }
}

// A point at P_w first made by keyframe `by`, without observations (made while a BA solved).
MapPointId add_point_made_by(Map* map, const Eigen::Vector3d& P_w, KeyFrameId by) {
  auto p = std::make_unique<MapPoint>();
  p->P_w = P_w;
  p->first_keyframe = by;
  return map->add_point(std::move(p));
}

TEST(LoopGlobalBa, PullsNoisyPointsOntoTheirObservations) {
  // The points start 5 cm off and BA brings them back (keyframes held).
  Rig rig = make_rig3_fisheye();
  KeyframeMap m;
  make_keyframe_map(rig, {yaw_pose(0.0, Eigen::Vector3d(0, 0, 1.5)), yaw_pose(0.1, Eigen::Vector3d(0.5, 0.1, 1.5))}, 2,
                    Eigen::Vector3d(0.05, -0.03, 0.04), &m);
  BaOptions options;
  options.max_iterations = 20;
  const MapGlobalBaReport report = global_bundle_adjust_map(&m.map, rig, false, options);
  EXPECT_GT(report.ba.num_used, 50);
  for (std::size_t i = 0; i < m.truth.size(); ++i) EXPECT_LT((m.map.point(m.pids[i])->P_w - m.truth[i]).norm(), 1e-3);
  EXPECT_EQ(report.removed_observations, 0);
}

// Beside local mapping (realtime), a keyframe and points are made while the global BA solves:
// the write-back (run through the guard, which adds them first as the mapper would) moves them
// with the correction of their predecessor / first keyframe, so they stay where the optimised
// map has their neighbours.
TEST(LoopGlobalBa, KeyframesAndPointsMadeWhileItSolvesMoveWithTheMap) {
  Rig rig = make_rig3_fisheye();
  KeyframeMap m;
  const SE3 b = yaw_pose(0.1, Eigen::Vector3d(0.5, 0.1, 1.5));
  const SE3 b_start = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.03, -0.02, 0.01)) * b;
  make_keyframe_map(rig, {yaw_pose(0.0, Eigen::Vector3d(0, 0, 1.5)), b}, 1, Eigen::Vector3d::Zero(), &m);
  m.map.keyframe(m.ids[1])->T_w_b = b_start;  // observed from b, starting 3.7 cm off
  const SE3 T_c_start = yaw_pose(0.2, Eigen::Vector3d(0.9, 0.2, 1.5));
  const Eigen::Vector3d P_new(4.0, 0.5, 1.2), P_of_b(4.2, -0.4, 1.1);
  KeyFrameId c = kNoKeyFrame;
  MapPointId new_point = kNoMapPoint, point_of_b = kNoMapPoint;
  BaOptions options;
  options.max_iterations = 30;
  const MapGlobalBaReport report =
      global_bundle_adjust_map(&m.map, rig, false, options, [&](const std::function<void()>& write_back) {
        {
          std::lock_guard<std::mutex> lock(m.map.update_mutex());
          auto kf = std::make_unique<KeyFrame>();
          kf->T_w_b = T_c_start;
          kf->previous = m.ids[1];
          kf->cameras.resize(rig.size());
          c = m.map.add_keyframe(std::move(kf));
          new_point = add_point_made_by(&m.map, P_new, c);
          point_of_b = add_point_made_by(&m.map, P_of_b, m.ids[1]);
        }
        write_back();
      });
  // The second keyframe went back to its true pose: that is the correction to carry.
  const SE3& b_now = m.map.keyframe(m.ids[1])->T_w_b;
  EXPECT_LT((b_now.translation() - b.translation()).norm(), 1e-3);
  const SE3 correction = b_now * b_start.inverse();
  EXPECT_EQ(report.propagated_keyframes, 1);
  EXPECT_EQ(report.propagated_points, 2);
  const SE3 expected_c = correction * T_c_start;
  EXPECT_LT((m.map.keyframe(c)->T_w_b.translation() - expected_c.translation()).norm(), 1e-9);
  EXPECT_LT((m.map.point(new_point)->P_w - correction * P_new).norm(), 1e-9);
  EXPECT_LT((m.map.point(point_of_b)->P_w - correction * P_of_b).norm(), 1e-9);
  EXPECT_GT((correction * P_new - P_new).norm(), 0.01);  // the correction is not trivial
}

// The BA of a window (a loop's welded area on a large map) moves the window's keyframes and
// their points only: an observer outside it is held, even a free one that starts off its truth.
// Made while it solved: a keyframe follows its predecessor (the window's c) and a point first
// made by the held b stays where it was made.
TEST(LoopGlobalBa, WindowMovesItsKeyframesOnly) {
  Rig rig = make_rig3_fisheye();
  KeyframeMap m;
  const SE3 a = yaw_pose(0.0, Eigen::Vector3d(0, 0, 1.5));
  const SE3 b = yaw_pose(0.1, Eigen::Vector3d(0.5, 0.1, 1.5));
  const SE3 c = yaw_pose(-0.1, Eigen::Vector3d(0.3, -0.4, 1.4));
  make_keyframe_map(rig, {a, b, c}, 1, Eigen::Vector3d::Zero(), &m);
  const SE3 offset(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.03, -0.02, 0.01));
  m.map.keyframe(m.ids[1])->T_w_b = offset * b;  // outside the window: must stay off
  m.map.keyframe(m.ids[2])->T_w_b = offset * c;  // the window
  const SE3 b_before = m.map.keyframe(m.ids[1])->T_w_b;
  const SE3 c_before = m.map.keyframe(m.ids[2])->T_w_b;
  BaOptions options;
  options.max_iterations = 30;
  KeyFrameId made = kNoKeyFrame;
  MapPointId point_of_b = kNoMapPoint;
  const SE3 made_at = yaw_pose(0.3, Eigen::Vector3d(0.9, 0.3, 1.5));
  const Eigen::Vector3d P_of_b(4.2, -0.4, 1.1);
  // a and b both see all of c's points: both are held (at most 2).
  const MapGlobalBaReport report = bundle_adjust_map_window(
      &m.map, rig, false, options, {m.ids[2]}, 2, [&](const std::function<void()>& write_back) {
        {
          std::lock_guard<std::mutex> lock(m.map.update_mutex());
          auto kf = std::make_unique<KeyFrame>();
          kf->T_w_b = made_at;
          kf->cameras.resize(rig.size());
          made = m.map.add_keyframe(std::move(kf));
          point_of_b = add_point_made_by(&m.map, P_of_b, m.ids[1]);
        }
        write_back();
      });
  EXPECT_GT(report.ba.num_used, 80);  // 30 points in three keyframes
  EXPECT_EQ(m.map.keyframe(m.ids[1])->T_w_b.translation(), b_before.translation());
  const SE3& c_now = m.map.keyframe(m.ids[2])->T_w_b;
  EXPECT_GT((c_now.translation() - c_before.translation()).norm(), 0.005);  // between the exact a and the shifted b
  EXPECT_EQ(report.propagated_keyframes, 1);
  EXPECT_LT((m.map.keyframe(made)->T_w_b.translation() - (c_now * c_before.inverse() * made_at).translation()).norm(),
            1e-9);
  EXPECT_EQ(report.propagated_points, 0);
  EXPECT_EQ(m.map.point(point_of_b)->P_w, P_of_b);

  // The whole map's BA of the same start does move b (a is its only anchor).
  KeyframeMap g;
  make_keyframe_map(rig, {a, b, c}, 1, Eigen::Vector3d::Zero(), &g);
  g.map.keyframe(g.ids[1])->T_w_b = offset * b;
  g.map.keyframe(g.ids[2])->T_w_b = offset * c;
  global_bundle_adjust_map(&g.map, rig, false, options);
  EXPECT_LT((g.map.keyframe(g.ids[1])->T_w_b.translation() - b.translation()).norm(), 5e-3);

  EXPECT_EQ(bundle_adjust_map_window(&m.map, rig, false, options, {}, 2).ba.num_used, 0);
  EXPECT_THROW(bundle_adjust_map_window(&m.map, rig, false, options, {m.ids[2]}, -1), Error);
}

TEST(LoopCloser, RejectsBadInput) {
  Map map;
  auto rig = std::make_shared<const Rig>(make_rig3_fisheye());
  const OrbFrontend orb;
  EXPECT_THROW(LoopCloser(&map, nullptr, orb, rig), Error);
  EXPECT_THROW(LoopCloser(&map, std::make_shared<const Vocabulary>(), orb, rig), Error);
}

// Rendered room keyframes: a first pass around the room, then a revisit of places 3..6 whose
// poses and points drifted (placed by a yaw of 4 deg and a 30 cm shift, as odometry would have
// left them). Fed keyframe by keyframe, the closer detects the revisit, verifies it, corrects
// the drift and fuses the revisit's points into the first pass's.
TEST(LoopCloser, ClosesARenderedRevisitAndRemovesTheDrift) {
  constexpr int64_t kSecond = 1000000000;
  constexpr int kMapped = 16;
  const test::FisheyeViews room(7);
  const OrbFrontend orb = test::make_orb();
  auto vocabulary = std::make_shared<const Vocabulary>(test::test_vocabulary());
  auto rig = std::make_shared<const Rig>(room.rig());
  Map map;
  map.set_rig(rig);
  std::vector<test::PassPose> first, revisit;
  for (int i = 0; i < kMapped; ++i) {
    const double a = 2.0 * kPi * i / kMapped;
    first.push_back({test::body_pose(2.2 * std::cos(a), 1.3 * std::sin(a), 1.4, a + 0.5 * kPi), i * kSecond});
  }
  for (int i = 3; i <= 6; ++i) {
    const double a = 2.0 * kPi * i / kMapped;
    revisit.push_back({test::body_pose(2.1 * std::cos(a), 1.2 * std::sin(a), 1.45, a + 0.5 * kPi + 0.1),
                       (100 + i) * kSecond});
  }
  const SE3 drift = yaw_pose(4.0 * kPi / 180.0, Eigen::Vector3d(0.3, -0.2, 0.0));
  const std::vector<KeyFrameId> a =
      test::add_pass(&map, room, orb, *vocabulary, first, SE3(), -1, 300);
  const std::vector<KeyFrameId> b = test::add_pass(&map, room, orb, *vocabulary, revisit, drift, -1, 400);
  map.keyframe(a.front())->fixed = true;

  LoopCloserOptions options;
  // The room is small: the first pass's opposite sides see the same walls (a true, drift-free
  // loop), so only keyframes 50 s older are candidates here.
  options.min_keyframe_gap = 0;
  options.query.exclude_recent_ns = 50 * kSecond;
  options.direct_index_levels_up = test::kDirectLevelsUp;
  options.global_ba_options.max_iterations = 20;
  // No wall-clock caps: on a loaded machine a capped BA stops early (0.068 m instead of 0.031 m
  // seen in a clean-clone run), and the test must not depend on the load.
  options.global_ba_options.max_solver_time_s = 1e9;
  options.verifier.ba.max_solver_time_s = 1e9;
  options.correction.pose_graph.max_solver_time_s = 1e9;
  LoopCloser closer(&map, vocabulary, orb, rig, options);
  auto error_of = [&](KeyFrameId id, const SE3& truth) {
    return (map.keyframe(id)->T_w_b.translation() - truth.translation()).norm();
  };
  double before = 0.0;
  for (std::size_t j = 0; j < b.size(); ++j) before = std::max(before, error_of(b[j], revisit[j].T_w_b));
  EXPECT_GT(before, 0.3);

  for (KeyFrameId id : a) EXPECT_FALSE(closer.process_keyframe(id, false).accepted);
  int accepted = 0;
  LoopQueryResult loop;
  for (KeyFrameId id : b) {
    const LoopQueryResult r = closer.process_keyframe(id, false);
    if (r.accepted) {
      ++accepted;
      loop = r;
    }
  }
  ASSERT_EQ(accepted, 1);
  const LoopClosingStats& stats = closer.stats();
  EXPECT_EQ(stats.accepted, 1);
  EXPECT_GE(stats.detected, 1);
  // The first keyframe finds an empty database; the third revisit completes the consistency
  // check; the fourth is not queried (keyframes_after_loop).
  EXPECT_EQ(stats.queries, static_cast<int64_t>(a.size() - 1 + 3));
  ASSERT_EQ(stats.loop_queries.size(), 1u);
  EXPECT_EQ(stats.loop_queries[0], b[2]);
  ASSERT_EQ(stats.loop_candidates.size(), 1u);
  EXPECT_GE(stats.loop_candidates[0], a[2]);
  EXPECT_LE(stats.loop_candidates[0], a[7]);
  EXPECT_GE(loop.verification.num_inliers, options.verifier.min_inliers);
  EXPECT_GT(loop.correction.points_fused + loop.correction.observations_added, 20);
  // Then the first pass's neighbourhood is fused into every revisit keyframe, not only the query.
  std::printf("fusion: %d fused, %d observations added in %d keyframes from %d old points\n", loop.fusion.fused,
              loop.fusion.observations_added, loop.fusion.current_keyframes, loop.fusion.old_points);
  EXPECT_EQ(loop.fusion.current_keyframes, 3);  // the query and the two revisit keyframes before it
  EXPECT_GT(loop.fusion.fused + loop.fusion.observations_added, 50);
  int revisit_sharing_old_points = 0;
  for (KeyFrameId id : {b[0], b[1]}) {
    bool shares = false;
    for (const auto& [other, shared] : map.covisible_keyframes(id, 15)) shares = shares || (other <= a.back() && shared > 0);
    revisit_sharing_old_points += shares;
  }
  EXPECT_EQ(revisit_sharing_old_points, 2);
  EXPECT_GT(loop.global_ba.ba.num_used, 0);
  double after = 0.0;
  for (std::size_t j = 0; j < b.size(); ++j) after = std::max(after, error_of(b[j], revisit[j].T_w_b));
  std::printf("revisit keyframes: error %.3f -> %.3f m; query %.1f ms, correction %.1f ms, global BA %.1f ms\n",
              before, after, loop.query_ms, loop.correction_ms, loop.global_ba_ms);
  EXPECT_LT(after, 0.05);
}

}  // namespace
}  // namespace geoflow
