#include "tracking/feature_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "tracking/sim_scene.h"
#include "tracking/stage1_tracker.h"

namespace geoflow {
namespace {

const test::SimScene& fisheye_scene() { return test::shared_fisheye_scene(); }

TEST(FeatureTracker, FollowsGroundTruthProjectionsOnRenderedFisheyeImages) {
  const test::SimScene& scene = fisheye_scene();
  const Rig& rig = scene.rig();
  TrackingOptions options;
  OrbFrontend orb;
  std::vector<double> errors, motion;
  const std::size_t a = scene.first_moving_frame(), b = a + 2;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    FeatureTracker tracker(rig.model(k), options);
    const auto t0 = std::chrono::steady_clock::now();
    tracker.add_image(scene.image(a, k));
    FeatureSet detected;
    tracker.detect(orb, {}, &detected);
    ASSERT_GT(detected.size(), 100u) << "camera " << k;
    const std::vector<int> chosen = select_spread_keypoints(
        detected.keypoints, {}, 15.0, 180, rig.model(k).width(), rig.model(k).height());
    std::vector<Eigen::Vector2f> from;
    std::vector<Eigen::Vector3d> points;
    for (int i : chosen) {
      Eigen::Vector3d P;
      if (scene.surface_point(a, k, detected.keypoints[i].uv.cast<double>(), &P)) {
        from.push_back(detected.keypoints[i].uv);
        points.push_back(P);
      }
    }
    // Two frames later (0.1 s of walking motion).
    tracker.add_image(scene.image(b, k));
    std::vector<Eigen::Vector2f> to;
    std::vector<uint8_t> ok;
    tracker.track(from, {}, &to, &ok);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    int tracked = 0;
    for (std::size_t i = 0; i < from.size(); ++i) {
      Eigen::Vector2d truth;
      if (!ok[i] || !rig.project(k, scene.pose(b), points[i], &truth) ||
          !scene.visible(b, k, points[i]))
        continue;
      errors.push_back((truth - to[i].cast<double>()).norm());
      motion.push_back((truth - from[i].cast<double>()).norm());
      ++tracked;
    }
    EXPECT_GT(tracked, 0.6 * from.size()) << "camera " << k;
    std::printf("camera %zu: %zu tracks, %d followed, %.1f ms (2 pyramids, detect, flow)\n", k,
                from.size(), tracked, ms);
  }
  ASSERT_FALSE(errors.empty());
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  const double median = errors[errors.size() / 2];
  std::nth_element(motion.begin(), motion.begin() + motion.size() / 2, motion.end());
  std::printf("median flow error %.3f px over %zu tracks (median motion %.1f px)\n", median,
              errors.size(), motion[motion.size() / 2]);
  EXPECT_GT(motion[motion.size() / 2], 3.0);
  EXPECT_LT(median, 0.5);
}

TEST(FeatureTracker, RotationSeededFlowOnFewLevelsFollowsGroundTruth) {
  // The IMU's rotation turns each bearing; the unknown translation leaves a few pixels for
  // the flow on klt_predicted_levels (with the full pyramid as the fallback).
  const test::SimScene& scene = fisheye_scene();
  const Rig& rig = scene.rig();
  TrackingOptions options;
  OrbFrontend orb;
  std::vector<double> errors, residual_motion;
  const std::size_t a = scene.first_moving_frame() + 6, b = a + 1;
  int total = 0, followed = 0;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    FeatureTracker tracker(rig.model(k), options);
    tracker.add_image(scene.image(a, k));
    FeatureSet detected;
    tracker.detect(orb, {}, &detected);
    std::vector<Eigen::Vector2f> from;
    std::vector<Eigen::Vector3d> points;
    for (int i : select_spread_keypoints(detected.keypoints, {}, 15.0, 180, rig.model(k).width(),
                                         rig.model(k).height())) {
      Eigen::Vector3d P;
      if (!scene.surface_point(a, k, detected.keypoints[i].uv.cast<double>(), &P)) continue;
      from.push_back(detected.keypoints[i].uv);
      points.push_back(P);
    }
    const Eigen::Matrix3d R_cur_prev =
        ((scene.pose(b) * rig.T_b_c(k)).inverse() * (scene.pose(a) * rig.T_b_c(k))).rotation();
    const std::vector<Eigen::Vector2f> seeds =
        rotation_compensated_seeds(rig.model(k), R_cur_prev, from);
    tracker.add_image(scene.image(b, k));
    std::vector<Eigen::Vector2f> to;
    std::vector<uint8_t> ok;
    tracker.track(from, seeds, &to, &ok, std::vector<uint8_t>(from.size(), 1));
    for (std::size_t i = 0; i < from.size(); ++i) {
      Eigen::Vector2d truth;
      if (!rig.project(k, scene.pose(b), points[i], &truth) || !rig.model(k).in_image(truth, 10) ||
          !scene.visible(b, k, points[i])) {
        continue;
      }
      ++total;
      if (!ok[i]) continue;
      ++followed;
      errors.push_back((truth - to[i].cast<double>()).norm());
      residual_motion.push_back((truth - seeds[i].cast<double>()).norm());
    }
  }
  ASSERT_GT(total, 300);
  std::sort(errors.begin(), errors.end());
  std::sort(residual_motion.begin(), residual_motion.end());
  std::printf(
      "rotation-seeded: %d of %d followed, median error %.3f px, 95%% %.3f px; seed off by median "
      "%.1f px, max %.1f px\n",
      followed, total, errors[errors.size() / 2], errors[errors.size() * 95 / 100],
      residual_motion[residual_motion.size() / 2], residual_motion.back());
  EXPECT_GT(followed, 0.95 * total);
  EXPECT_LT(errors[errors.size() / 2], 0.5);
  EXPECT_LT(errors[errors.size() * 95 / 100], 1.0);
}

TEST(FeatureTracker, BlackImageLosesEveryTrackWithoutCrashing) {
  const test::SimScene& scene = fisheye_scene();
  const CameraModel& model = scene.rig().model(0);
  FeatureTracker tracker(model, TrackingOptions());
  tracker.add_image(scene.image(0, 0));
  OrbFrontend orb;
  FeatureSet detected;
  tracker.detect(orb, {}, &detected);
  std::vector<Eigen::Vector2f> from;
  for (const Keypoint& kp : detected.keypoints) from.push_back(kp.uv);
  tracker.add_image(cv::Mat::zeros(model.height(), model.width(), CV_8UC1));
  std::vector<Eigen::Vector2f> to;
  std::vector<uint8_t> ok;
  tracker.track(from, {}, &to, &ok);
  EXPECT_EQ(std::count(ok.begin(), ok.end(), 1), 0);
  FeatureSet none;
  tracker.detect(orb, {}, &none);
  EXPECT_EQ(none.size(), 0u);
}

TEST(FeatureTracker, DetectionMaskBlocksTracksAndTheFisheyeBorder) {
  const test::SimScene& scene = fisheye_scene();
  const CameraModel& model = scene.rig().model(1);
  TrackingOptions options;
  options.min_track_distance_px = 20.0;
  FeatureTracker tracker(model, options);
  tracker.add_image(scene.image(0, 1));
  const std::vector<Eigen::Vector2f> occupied = {Eigen::Vector2f(320.0f, 240.0f),
                                                 Eigen::Vector2f(200.5f, 300.0f)};
  OrbFrontend orb;
  FeatureSet detected;
  tracker.detect(orb, occupied, &detected);
  ASSERT_GT(detected.size(), 50u);
  for (const Keypoint& kp : detected.keypoints) {
    for (const Eigen::Vector2f& o : occupied) EXPECT_GT((kp.uv - o).norm(), 19.0f);
    EXPECT_TRUE(tracker.is_valid(kp.uv)) << kp.uv.transpose();
  }
  // Corners of the 640x480 image lie outside the 190 deg image circle.
  EXPECT_FALSE(tracker.is_valid(Eigen::Vector2f(2.0f, 2.0f)));
  EXPECT_TRUE(tracker.is_valid(Eigen::Vector2f(320.0f, 240.0f)));
}

TEST(FeatureTracker, SpreadSelectionKeepsDistanceAndStrongestFirst) {
  std::vector<Keypoint> c(4);
  c[0].uv = {10, 10};
  c[0].response = 1.0f;
  c[1].uv = {12, 10};  // too close to 0, stronger: wins
  c[1].response = 5.0f;
  c[2].uv = {50, 50};
  c[2].response = 2.0f;
  c[3].uv = {90, 90};  // next to an occupied position
  c[3].response = 3.0f;
  const std::vector<int> chosen =
      select_spread_keypoints(c, {Eigen::Vector2f(92, 90)}, 10.0, 10, 100, 100);
  EXPECT_EQ(chosen, (std::vector<int>{1, 2}));
  EXPECT_EQ(select_spread_keypoints(c, {}, 10.0, 1, 100, 100), (std::vector<int>{1}));
}

TEST(FeatureTracker, RejectsWrongImages) {
  const test::SimScene& scene = fisheye_scene();
  FeatureTracker tracker(scene.rig().model(0), TrackingOptions());
  EXPECT_THROW(tracker.add_image(cv::Mat::zeros(10, 10, CV_8UC1)), Error);
  EXPECT_THROW(tracker.add_image(cv::Mat::zeros(480, 640, CV_32FC1)), Error);
  TrackingOptions bad;
  bad.klt_window = 20;
  EXPECT_THROW(FeatureTracker(scene.rig().model(0), bad), Error);
}

}  // namespace
}  // namespace geoflow
