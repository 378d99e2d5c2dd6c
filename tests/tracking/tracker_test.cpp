#include "tracking/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <opencv2/core/utility.hpp>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "geometry/so3.h"
#include "tracking/ground_truth_initializer.h"
#include "tracking/sim_scene.h"

namespace geoflow {
namespace {

constexpr double kDeg = M_PI / 180.0;
using test::GroundTruthInitializer;

struct TrackerRun {
  std::vector<TrackingResult> results;
  std::vector<double> position_error, rotation_error;
};

struct RunSetup {
  bool use_imu = true;
  bool imu_initialized = true;
  std::size_t start = 0;    // first frame given to the tracker
  std::size_t init_at = 0;  // frame the initializer succeeds on
  std::size_t frames = 6;
  std::vector<std::size_t> black_cameras;  // black from black_from on
  std::size_t black_from = 0;
  std::size_t black_until = 1u << 30;
  Eigen::Vector3d velocity_error = Eigen::Vector3d::Zero();
  int threads = 1;
  bool noisy_imu = false;
  int link_every = 1;
  int corrupt_every = 0;
  // Called after frame i was tracked (the test's stand-in for the mapper); may edit the map,
  // and returns the body pose the truth becomes in the (possibly moved) world.
  std::function<void(std::size_t, Tracker*, Map*)> after_frame;
  // Called with each frame's result before after_frame.
  std::function<void(std::size_t, const TrackingResult&, const Map&)> on_result;
  bool anchor_alignment = true;
  double reattach_below_ratio = TrackingOptions().reattach_below_ratio;
  SE3 world_correction;  // truth poses are compared as world_correction * T_w_b from correct_from
                         // on
  std::size_t correct_from = 1u << 30;
};

TrackerRun run_tracker(const RunSetup& s) {
  const test::SimScene& scene = test::shared_fisheye_scene();
  auto rig = std::make_shared<const Rig>(scene.rig());
  Map map;
  map.set_rig(rig);
  OrbFrontend orb;
  TrackingOptions options;
  options.use_imu = s.use_imu;
  options.threads = s.threads;
  options.anchor_alignment = s.anchor_alignment;
  options.reattach_below_ratio = s.reattach_below_ratio;
  GroundTruthInitializer init(scene, s.init_at, s.imu_initialized, s.velocity_error);
  init.link_every = s.link_every;
  init.corrupt_every = s.corrupt_every;
  if (s.noisy_imu) init.bias = scene.noisy_bias(s.init_at);
  Tracker tracker(*rig, orb, options, scene.imu_noise(), &map, &init);
  TrackerRun run;
  for (std::size_t i = s.start; i < s.start + s.frames; ++i) {
    const bool black = i >= s.black_from && i < s.black_until;
    TrackingResult r = tracker.process(
        scene.frame(i, black ? s.black_cameras : std::vector<std::size_t>{}, s.noisy_imu));
    const SE3 truth = i >= s.correct_from ? s.world_correction * scene.pose(i) : scene.pose(i);
    const SE3 d = truth.inverse() * r.frame.T_w_b;
    run.position_error.push_back(d.translation().norm());
    run.rotation_error.push_back(Eigen::AngleAxisd(d.quaternion()).angle() / kDeg);
    if (s.on_result) s.on_result(i, r, map);
    run.results.push_back(std::move(r));
    if (s.after_frame) s.after_frame(i, &tracker, &map);
  }
  return run;
}

void print_timings(const char* what, const TrackerRun& run, std::size_t skip) {
  StageTimes wall, cpu;
  int n = 0;
  auto add = [](StageTimes* sum, const StageTimes& t) {
    sum->flow_ms += t.flow_ms;
    sum->extraction_ms += t.extraction_ms;
    sum->stage1_ms += t.stage1_ms;
    sum->stage2_ms += t.stage2_ms;
    sum->motion_ba_ms += t.motion_ba_ms;
    sum->total_ms += t.total_ms;
  };
  for (std::size_t i = skip; i < run.results.size(); ++i, ++n) {
    add(&wall, run.results[i].timings);
    add(&cpu, run.results[i].timings.cpu);
  }
  if (n == 0) return;
  int iterations = 0;
  for (std::size_t i = skip; i < run.results.size(); ++i)
    iterations += run.results[i].motion_ba_iterations;
  std::printf("%s: %.1f motion-BA iterations per frame\n", what,
              static_cast<double>(iterations) / n);
  for (const auto& [name, t] : {std::make_pair("wall", wall), std::make_pair("cpu", cpu)}) {
    std::printf(
        "%s, %s ms per multi-frame (mean of %d): flow %.2f, extraction %.2f, stage1 %.2f, stage2 "
        "%.2f, motion BA %.2f, total %.2f\n",
        what, name, n, t.flow_ms / n, t.extraction_ms / n, t.stage1_ms / n, t.stage2_ms / n,
        t.motion_ba_ms / n, t.total_ms / n);
  }
}

std::size_t moving() { return test::shared_fisheye_scene().first_moving_frame(); }

TEST(Tracker, TracksRenderedFisheyeFramesWithTheImu) {
  // Everything on this thread, so the CPU figures printed below hold all the work.
  const int cv_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 8;
  const TrackerRun run = run_tracker(s);
  EXPECT_TRUE(run.results[0].initialized_now);
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    const TrackingResult& r = run.results[i];
    EXPECT_EQ(r.state, TrackingState::kTracking) << i;
    EXPECT_TRUE(r.used_imu) << i;
    EXPECT_GT(r.map_inliers, 200) << i;
    EXPECT_LT(run.position_error[i], 0.01) << i;
    EXPECT_LT(run.rotation_error[i], 0.2) << i;
    ASSERT_TRUE(r.frame.imu_from_keyframe.has_value());
    EXPECT_NEAR(r.frame.imu_from_keyframe->dt(), 1e-9 * (r.frame.t_ns - run.results[0].frame.t_ns),
                1e-9);
    EXPECT_EQ(r.frame.reference_keyframe, run.results[0].frame.reference_keyframe);
    for (const CameraTrackingStats& c : r.cameras) {
      EXPECT_GT(c.map_points, 50);
      EXPECT_FALSE(c.lost);
    }
  }
  std::printf("max error %.2f mm %.3f deg\n",
              1e3 * *std::max_element(run.position_error.begin(), run.position_error.end()),
              *std::max_element(run.rotation_error.begin(), run.rotation_error.end()));
  print_timings("3 fisheye 640x480, IMU", run, 1);
  cv::setNumThreads(cv_threads);
}

TEST(Tracker, AnchorAlignmentKeepsMapPointTracksOnTheirPoints) {
  // 1.5 s against the ground-truth map of one frame (no mapper): the pixel error of every
  // map-point track against its point's true projection, with and without the anchor refinement.
  const test::SimScene& scene = test::shared_fisheye_scene();
  auto run_with = [&](bool anchors, int* aligned) {
    RunSetup s;
    s.start = s.init_at = moving();
    s.frames = 30;
    s.anchor_alignment = anchors;
    std::vector<double> errors;
    s.on_result = [&](std::size_t i, const TrackingResult& r, const Map& map) {
      if (i + 1 < s.start + s.frames) {
        if (i > s.start) {
          for (const CameraTrackingStats& c : r.cameras) *aligned += c.anchor_aligned;
        }
        return;
      }
      for (std::size_t k = 0; k < r.frame.cameras.size(); ++k) {
        const FrameCamera& c = r.frame.cameras[k];
        for (std::size_t j = 0; j < c.size(); ++j) {
          const MapPoint* p = c.point_ids[j] == kNoMapPoint ? nullptr : map.point(c.point_ids[j]);
          Eigen::Vector2d truth;
          if (p == nullptr || !scene.rig().project(k, scene.pose(i), p->P_w, &truth)) continue;
          errors.push_back((truth - c.keypoints[j].uv.cast<double>()).norm());
        }
      }
    };
    run_tracker(s);
    std::sort(errors.begin(), errors.end());
    return errors;
  };
  int aligned_on = 0, aligned_off = 0;
  const std::vector<double> on = run_with(true, &aligned_on);
  const std::vector<double> off = run_with(false, &aligned_off);
  ASSERT_GT(on.size(), 100u);
  ASSERT_GT(off.size(), 100u);
  const double median_on = on[on.size() / 2], median_off = off[off.size() / 2];
  std::printf("map-point tracks after 30 frames: median error %.3f px aligned (%zu tracks, %d "
              "alignments), %.3f px flow only (%zu tracks)\n",
              median_on, on.size(), aligned_on, median_off, off.size());
  EXPECT_EQ(aligned_off, 0);
  EXPECT_GT(aligned_on, 28 * 100);
  EXPECT_LT(median_on, 0.7 * median_off);
  EXPECT_LT(median_on, 0.3);
}

TEST(Tracker, WithoutImuTheConstantVelocityPredictionIsCorrectedByStage1) {
  RunSetup s;
  s.use_imu = false;
  s.imu_initialized = false;
  s.start = s.init_at = moving() + 2;
  s.frames = 5;
  const TrackerRun run = run_tracker(s);
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    EXPECT_EQ(run.results[i].state, TrackingState::kTracking) << i;
    EXPECT_FALSE(run.results[i].used_imu);
    EXPECT_LT(run.position_error[i], 0.01) << i;
    EXPECT_LT(run.rotation_error[i], 0.2) << i;
  }
  // The first tracked frame predicted "no motion": its flow seeds were a walking step off.
  const SE3 step = test::shared_fisheye_scene().pose(s.start).inverse() *
                   test::shared_fisheye_scene().pose(s.start + 1);
  EXPECT_GT(step.translation().norm(), 0.02);
  print_timings("3 fisheye 640x480, no IMU", run, 1);
}

TEST(Tracker, ABlackCameraDoesNotLoseTrackingAndItsMapPointsComeBack) {
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 7;
  s.black_cameras = {1};
  s.black_from = s.start + 2;
  s.black_until = s.start + 4;
  const TrackerRun run = run_tracker(s);
  for (std::size_t j = 1; j < run.results.size(); ++j) {
    const TrackingResult& r = run.results[j];
    EXPECT_EQ(r.state, TrackingState::kTracking) << j;
    EXPECT_LT(run.position_error[j], 0.01) << j;
    EXPECT_LT(run.rotation_error[j], 0.2) << j;
  }
  for (std::size_t j = 2; j < 4; ++j) {
    EXPECT_EQ(run.results[j].cameras[1].tracks, 0) << j;
    EXPECT_TRUE(run.results[j].cameras[1].lost) << j;
    EXPECT_GT(run.results[j].cameras[0].map_points, 100) << j;
  }
  // Back from black: detection runs and the keyframe's points are re-attached by descriptor.
  const CameraTrackingStats& back = run.results[4].cameras[1];
  EXPECT_TRUE(back.ran_detection);
  EXPECT_GT(back.reattached, 40);
  EXPECT_GT(back.map_points, 40);
  EXPECT_GT(run.results[6].cameras[1].map_points, 40);
}

TEST(Tracker, SameInputGivesBitIdenticalOutput) {
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 4;
  s.threads = 0;  // per-camera threads must not change anything
  const TrackerRun a = run_tracker(s);
  s.threads = 1;
  const TrackerRun b = run_tracker(s);
  ASSERT_EQ(a.results.size(), b.results.size());
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    const Frame& fa = a.results[i].frame;
    const Frame& fb = b.results[i].frame;
    EXPECT_EQ(fa.T_w_b.matrix(), fb.T_w_b.matrix()) << i;
    EXPECT_EQ(fa.v_w, fb.v_w) << i;
    ASSERT_EQ(fa.cameras.size(), fb.cameras.size());
    for (std::size_t k = 0; k < fa.cameras.size(); ++k) {
      EXPECT_EQ(fa.cameras[k].track_ids, fb.cameras[k].track_ids);
      EXPECT_EQ(fa.cameras[k].point_ids, fb.cameras[k].point_ids);
      ASSERT_EQ(fa.cameras[k].size(), fb.cameras[k].size());
      for (std::size_t j = 0; j < fa.cameras[k].size(); ++j) {
        EXPECT_EQ(fa.cameras[k].keypoints[j].uv, fb.cameras[k].keypoints[j].uv);
      }
    }
  }
}

TEST(Tracker, AllCamerasBlackCoastsOnTheImuThenAsksForANewMap) {
  const test::SimScene& scene = test::shared_fisheye_scene();
  auto rig = std::make_shared<const Rig>(scene.rig());
  Map map;
  map.set_rig(rig);
  OrbFrontend orb;
  TrackingOptions options;
  const std::size_t a = moving();
  GroundTruthInitializer init(scene, a, true);
  Tracker tracker(*rig, orb, options, scene.imu_noise(), &map, &init);
  ASSERT_TRUE(tracker.process(scene.frame(a)).initialized_now);
  EXPECT_EQ(tracker.process(scene.frame(a + 1)).state, TrackingState::kTracking);
  const std::vector<std::size_t> all = {0, 1, 2};
  std::size_t i = a + 2;
  TrackingResult r = tracker.process(scene.frame(i, all));
  EXPECT_EQ(r.state, TrackingState::kLost);
  const int64_t lost_at = scene.time(i);
  double worst = 0.0;
  while (r.state == TrackingState::kLost) {
    ASSERT_LT(i + 1, scene.num_frames());
    r = tracker.process(scene.frame(++i, all));
    EXPECT_FALSE(r.keyframe.make);
    EXPECT_EQ(r.map_inliers, 0);
    worst = std::max(worst, (r.frame.T_w_b.translation() - scene.pose(i).translation()).norm());
  }
  EXPECT_EQ(r.state, TrackingState::kNeedsNewMap);
  const double coasted = 1e-9 * (scene.time(i) - lost_at);
  EXPECT_GT(coasted, options.max_coast_s);
  EXPECT_LT(coasted, options.max_coast_s + 0.1);
  // Noise-free IMU and the true velocity: coasting stays close for the second it lasts.
  EXPECT_LT(worst, 0.05);
  std::printf("coasted %.2f s, worst position error %.1f mm\n", coasted, 1e3 * worst);
  // No reset loop: it stays there until the owner starts a new map.
  EXPECT_EQ(tracker.process(scene.frame(++i, all)).state, TrackingState::kNeedsNewMap);
  Map fresh;
  const int resets = init.resets;
  tracker.start_new_map(&fresh);
  EXPECT_EQ(init.resets, resets + 1);
  EXPECT_EQ(tracker.state(), TrackingState::kNotInitialized);
  // The initializer builds the new map on the next (visible) frame.
  r = tracker.process(scene.frame(++i));
  EXPECT_TRUE(r.initialized_now);
  EXPECT_GT(fresh.num_points(), 100u);
  r = tracker.process(scene.frame(++i));
  EXPECT_EQ(r.state, TrackingState::kTracking);
}

TEST(Tracker, BeforeInitialisationFeaturesAreTrackedWithStableIds) {
  const test::SimScene& scene = test::shared_fisheye_scene();
  Map map;
  OrbFrontend orb;
  TrackingOptions options;
  GroundTruthInitializer init(scene, 1u << 30, true);  // never succeeds
  Tracker tracker(scene.rig(), orb, options, scene.imu_noise(), &map, &init);
  const std::size_t a = moving();
  TrackingResult r0 = tracker.process(scene.frame(a));
  TrackingResult r1 = tracker.process(scene.frame(a + 1));
  EXPECT_EQ(init.calls, 2);
  EXPECT_EQ(r1.state, TrackingState::kNotInitialized);
  EXPECT_EQ(map.num_keyframes(), 0u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_GT(r0.cameras[k].detected, 100);
    EXPECT_GT(r1.cameras[k].flowed, 100);
    // Flowed tracks keep their ids; ids are unique over cameras.
    int kept = 0;
    for (int64_t id : r1.frame.cameras[k].track_ids) {
      kept +=
          std::count(r0.frame.cameras[k].track_ids.begin(), r0.frame.cameras[k].track_ids.end(), id)
              ? 1
              : 0;
      for (std::size_t o = 0; o < 3; ++o) {
        if (o == k) continue;
        EXPECT_EQ(std::count(r1.frame.cameras[o].track_ids.begin(),
                             r1.frame.cameras[o].track_ids.end(), id),
                  0);
      }
    }
    EXPECT_EQ(kept, r1.cameras[k].flowed);
    for (bool in : r1.frame.cameras[k].inlier) EXPECT_TRUE(in);  // stage 2 checked them all
  }
  EXPECT_THROW(tracker.process(scene.frame(a + 1)), Error);  // time must increase
  MultiFrame two = scene.frame(a + 2);
  two.images.pop_back();
  EXPECT_THROW(tracker.process(two), Error);
}

TEST(Tracker, AsksForKeyframesButNotOnConsecutiveFrames) {
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 12;
  const TrackerRun run = run_tracker(s);
  int made = 0;
  std::size_t last = 0;
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    if (!run.results[i].keyframe.make) continue;
    ++made;
    if (last > 0) {
      EXPECT_GE(i - last, 2u);
    }
    last = i;
  }
  // Nobody inserts keyframes here, so requests repeat: at least the interval rule (0.5 s).
  EXPECT_GE(made, 1);
}

TEST(Tracker, NoisyImuWithBiasesStaysAccurate) {
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 8;
  s.noisy_imu = true;
  const TrackerRun run = run_tracker(s);
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    EXPECT_EQ(run.results[i].state, TrackingState::kTracking) << i;
    EXPECT_LT(run.position_error[i], 0.01) << i;
    EXPECT_LT(run.rotation_error[i], 0.2) << i;
  }
  // The frame-to-frame bias estimate stays near the truth (it starts there).
  const ImuBias truth = test::shared_fisheye_scene().noisy_bias(s.start + s.frames - 1);
  EXPECT_LT((run.results.back().frame.bias.b_g - truth.b_g).norm(), 5e-3);
}

TEST(Tracker, FollowsTheMapWhenTheMapperMovesIt) {
  // After frame 2 the "mapper" applies a yaw and a shift to the whole map (as a pose-graph
  // correction would): the tracker re-anchors on the keyframe and continues in the new world.
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 6;
  const SE3 correction(so3_exp(Eigen::Vector3d(0.0, 0.0, 0.05)), Eigen::Vector3d(0.1, -0.2, 0.03));
  s.world_correction = correction;
  s.correct_from = s.start + 2;
  s.after_frame = [&](std::size_t i, Tracker*, Map* map) {
    if (i == s.start + 1)
      map->apply_similarity(1.0, correction.rotation(), correction.translation());
  };
  for (bool imu : {true, false}) {
    s.use_imu = imu;
    s.imu_initialized = imu;
    const TrackerRun run = run_tracker(s);
    for (std::size_t i = 1; i < run.results.size(); ++i) {
      // Re-anchored predictions: no track falls out of the search window, no link is lost.
      for (const CameraTrackingStats& c : run.results[i].cameras)
        EXPECT_EQ(c.stage1_rejected, 0) << i;
      EXPECT_GT(run.results[i].map_inliers, 0.9 * run.results[1].map_inliers) << i;
      EXPECT_EQ(run.results[i].state, TrackingState::kTracking) << i << " imu " << imu;
      EXPECT_LT(run.position_error[i], 0.01) << i << " imu " << imu;
      EXPECT_LT(run.rotation_error[i], 0.2) << i << " imu " << imu;
    }
  }
}

TEST(Tracker, TracksAdoptPointsTheMapperTriangulatesLater) {
  // The initializer links every second keypoint; after frame 1 the "mapper" adds points for
  // the rest of the keyframe's keypoints. The tracks with those ids pick them up.
  const test::SimScene& scene = test::shared_fisheye_scene();
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 4;
  s.link_every = 2;
  int added = 0;
  s.after_frame = [&](std::size_t i, Tracker*, Map* map) {
    if (i != s.start + 1) return;
    const KeyFrameId kf_id = map->newest_keyframe();
    const KeyFrame& kf = *map->keyframe(kf_id);
    for (std::size_t k = 0; k < kf.cameras.size(); ++k) {
      for (std::size_t j = 0; j < kf.cameras[k].size(); ++j) {
        if (kf.cameras[k].point_ids[j] != kNoMapPoint) continue;
        auto p = std::make_unique<MapPoint>();
        if (!scene.surface_point(s.start, k, kf.cameras[k].features.keypoints[j].uv.cast<double>(),
                                 &p->P_w))
          continue;
        const MapPointId id = map->add_point(std::move(p));
        map->add_observation(id, kf_id, static_cast<int>(k), static_cast<int>(j));
        ++added;
      }
    }
  };
  const TrackerRun run = run_tracker(s);
  ASSERT_GT(added, 200);
  for (std::size_t k = 0; k < 3; ++k) {
    const int before = run.results[1].cameras[k].map_points;
    const int after = run.results[2].cameras[k].map_points;
    EXPECT_LT(before, 0.6 * run.results[1].cameras[k].tracks) << k;
    EXPECT_GT(after, 0.9 * run.results[2].cameras[k].tracks) << k;
  }
  EXPECT_LT(run.position_error.back(), 0.01);
}

// Tracks that carry few map points (the initializer links one keypoint in eight: about 20 of
// 180 tracks per camera, below 25 % of them) make the tracker detect, and re-attach the local map
// to the detections, although the flow keeps enough tracks; with the rule off it does not detect.
// (Detections come only from the gaps between tracks, so points under 2D tracks stay unlinked.)
TEST(Tracker, TracksShortOfMapPointsReattachTheLocalMap) {
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 3;
  s.link_every = 8;
  const TrackerRun on = run_tracker(s);
  s.reattach_below_ratio = 0.0;
  const TrackerRun off = run_tracker(s);
  for (std::size_t k = 0; k < 3; ++k) {
    const CameraTrackingStats& a = on.results[1].cameras[k];
    const CameraTrackingStats& b = off.results[1].cameras[k];
    EXPECT_GT(b.flowed, 0.7 * 180) << k;  // the flow alone would not detect
    EXPECT_LT(b.map_points, 0.25 * 180) << k;
    EXPECT_FALSE(b.ran_detection) << k;
    EXPECT_TRUE(a.ran_detection) << k;
  }
  EXPECT_LT(on.position_error.back(), 0.01);
}

TEST(Tracker, SwitchesToTheImuWhenTheMapperInitialisesIt) {
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 6;
  s.imu_initialized = false;
  s.after_frame = [&](std::size_t i, Tracker* tracker, Map*) {
    if (i == s.start + 2) tracker->set_imu_initialized(true);
  };
  const TrackerRun run = run_tracker(s);
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    EXPECT_EQ(run.results[i].used_imu, i >= 3) << i;
    EXPECT_LT(run.position_error[i], 0.01) << i;
    EXPECT_LT(run.rotation_error[i], 0.2) << i;
  }
}

TEST(Tracker, RejectedLinksAreNotReadoptedButANewPointIs) {
  // Every 10th map point is 30 cm off: its tracks lose the link in stage 1 / motion BA and do
  // not pick the bad point up again from the keyframe; once the "mapper" replaces it with a
  // good point on the same keypoint, the track takes that one.
  const test::SimScene& scene = test::shared_fisheye_scene();
  RunSetup s;
  s.start = s.init_at = moving();
  s.frames = 5;
  s.corrupt_every = 10;
  int replaced = 0;
  s.after_frame = [&](std::size_t i, Tracker*, Map* map) {
    if (i != s.start + 2) return;
    const KeyFrameId kf_id = map->newest_keyframe();
    for (std::size_t k = 0; k < 3; ++k) {
      const KeyFrameCamera& c = map->keyframe(kf_id)->cameras[k];
      for (std::size_t j = 0; j < c.size(); j += 10) {
        if (c.point_ids[j] == kNoMapPoint) continue;
        map->erase_point(c.point_ids[j]);
        auto p = std::make_unique<MapPoint>();
        if (!scene.surface_point(s.start, k, c.features.keypoints[j].uv.cast<double>(), &p->P_w)) continue;
        map->add_observation(map->add_point(std::move(p)), kf_id, static_cast<int>(k), static_cast<int>(j));
        ++replaced;
      }
    }
  };
  const TrackerRun run = run_tracker(s);
  ASSERT_GT(replaced, 40);
  int rejected = 0;
  for (const CameraTrackingStats& c : run.results[1].cameras) {
    rejected += c.stage1_rejected + c.ba_outliers + c.epipolar_rejected;
  }
  EXPECT_GE(rejected, replaced * 9 / 10);
  for (std::size_t k = 0; k < 3; ++k) {
    const CameraTrackingStats& c1 = run.results[1].cameras[k];
    const CameraTrackingStats& c2 = run.results[2].cameras[k];
    const CameraTrackingStats& c3 = run.results[3].cameras[k];
    EXPECT_LT(c2.map_points, 0.93 * c2.tracks) << k;  // not re-adopted
    EXPECT_LE(c2.stage1_rejected + c2.ba_outliers, 2) << k;  // so not rejected again
    EXPECT_GT(c3.map_points, 0.97 * c3.tracks) << k;  // the new points are taken
    EXPECT_GT(c1.tracks, 100) << k;
  }
  for (std::size_t i = 1; i < run.results.size(); ++i) EXPECT_LT(run.position_error[i], 0.01) << i;
}

}  // namespace
}  // namespace geoflow
