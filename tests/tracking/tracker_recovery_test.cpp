// The tracker's answers to a wrong prediction (the flow's own pose replaces it) and to a failed
// frame (the local map is searched again before the frame is lost), on rendered fisheye frames
// against a ground-truth map, without the IMU.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <vector>

#include "features/orb/orb_frontend.h"
#include "tracking/ground_truth_initializer.h"
#include "tracking/sim_scene.h"
#include "tracking/tracker.h"

namespace geoflow {
namespace {

struct VisualTracker {
  explicit VisualTracker(std::size_t init_at)
      : scene(test::shared_fisheye_scene()),
        rig(std::make_shared<const Rig>(scene.rig())),
        init(scene, init_at, false) {
    map.set_rig(rig);
    options.use_imu = false;
    options.threads = 1;
    tracker = std::make_unique<Tracker>(*rig, orb, options, scene.imu_noise(), &map, &init);
  }
  double position_error(const TrackingResult& r, std::size_t i) const {
    return (r.frame.T_w_b.translation() - scene.pose(i).translation()).norm();
  }

  const test::SimScene& scene;
  std::shared_ptr<const Rig> rig;
  Map map;
  OrbFrontend orb;
  TrackingOptions options;
  test::GroundTruthInitializer init;
  std::unique_ptr<Tracker> tracker;
};

TEST(TrackerRecovery, AJumpTheConstantVelocityModelMissesIsStillTracked) {
  const std::size_t a = test::shared_fisheye_scene().first_moving_frame() + 2;
  VisualTracker t(a);
  ASSERT_TRUE(t.tracker->process(t.scene.frame(a)).initialized_now);
  // The new map's first prediction is "no motion"; skipping frames makes the image motion
  // several times the search radius (the situation of every new map on TUM fr1/rpy).
  const std::size_t b = a + 4;
  const SE3 step = t.scene.pose(a).inverse() * t.scene.pose(b);
  ASSERT_GT(step.translation().norm(), 0.05);
  const TrackingResult r = t.tracker->process(t.scene.frame(b));
  int rejected = 0, recovered = 0;
  for (const CameraTrackingStats& c : r.cameras) {
    rejected += c.stage1_rejected;
    recovered += c.recovered;
  }
  std::printf("jump of %.3f m: repredicted %d, recovery '%s', stage-1 rejected %d, recovered %d, inliers %d\n",
              step.translation().norm(), r.repredicted ? 1 : 0, r.recovery.c_str(), rejected, recovered,
              r.map_inliers);
  // Most flow results end outside the bounded search around the stale prediction (186 here);
  // the frame is tracked all the same. On these wide fisheyes the descriptor re-attachment of the
  // rejected points finds them (270 inliers), so neither the flow's pose nor the recovery is
  // needed: the re-prediction is exercised on real data (TUM fr1/rpy: ~10 frames of 300).
  EXPECT_GT(rejected, 50);
  EXPECT_EQ(r.state, TrackingState::kTracking);
  EXPECT_GT(r.map_inliers, 100);
  EXPECT_LT(t.position_error(r, b), 0.01);
}

TEST(TrackerRecovery, AFrameWhoseFlowFailsIsTrackedAgainFromTheLocalMap) {
  const std::size_t a = test::shared_fisheye_scene().first_moving_frame() + 2;
  VisualTracker t(a);
  ASSERT_TRUE(t.tracker->process(t.scene.frame(a)).initialized_now);
  ASSERT_EQ(t.tracker->process(t.scene.frame(a + 1)).state, TrackingState::kTracking);
  // Every camera black for one frame: no track survives it, and the frame after it has nothing
  // to flow from. Only a search of the local map in fresh detections can find the map again.
  const std::vector<std::size_t> all = {0, 1, 2};
  const TrackingResult dark = t.tracker->process(t.scene.frame(a + 2, all));
  EXPECT_EQ(dark.state, TrackingState::kLost);
  EXPECT_EQ(dark.recovery, "failed");
  const TrackingResult back = t.tracker->process(t.scene.frame(a + 3));
  EXPECT_EQ(back.state, TrackingState::kTracking);
  // Found again by the lost state's descriptor search around the prediction, or by the
  // recovery's re-search.
  int found = 0;
  for (const CameraTrackingStats& c : back.cameras) found += c.recovered + c.reattached;
  std::printf("after the blackout: recovery '%s', map points found again %d, inliers %d\n",
              back.recovery.c_str(), found, back.map_inliers);
  EXPECT_GT(found, 50);
  EXPECT_GE(back.map_inliers, t.options.min_tracked_total);
  EXPECT_LT(t.position_error(back, a + 3), 0.02);
  // It goes on tracking from there.
  const TrackingResult next = t.tracker->process(t.scene.frame(a + 4));
  EXPECT_EQ(next.state, TrackingState::kTracking);
  EXPECT_TRUE(next.recovery.empty());
  EXPECT_LT(t.position_error(next, a + 4), 0.02);
}

}  // namespace
}  // namespace geoflow
