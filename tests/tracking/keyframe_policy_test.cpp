#include "tracking/keyframe_policy.h"

#include <gtest/gtest.h>

#include "geometry/so3.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

KeyframePolicyInput quiet() {
  KeyframePolicyInput in;
  in.frames_since_keyframe = 5;
  in.seconds_since_keyframe = 0.2;
  in.mean_parallax_px = 3.0;
  in.tracked_map_points = 300;
  in.reference_map_points = 400;
  in.camera_tracks_at_keyframe = {150, 150, 150};
  in.camera_tracks_surviving = {120, 110, 130};
  return in;
}

TEST(KeyframePolicy, EachRuleFiresOnItsOwn) {
  const KeyframePolicyOptions o;
  EXPECT_FALSE(decide_keyframe(quiet(), o).make);

  KeyframePolicyInput in = quiet();
  in.seconds_since_keyframe = 0.5;
  EXPECT_EQ(decide_keyframe(in, o).reason, KeyframeReason::kInterval);

  in = quiet();
  in.tracked_map_points = 199;  // < 0.5 * 400
  EXPECT_EQ(decide_keyframe(in, o).reason, KeyframeReason::kTrackedRatio);
  in.tracked_map_points = 200;
  EXPECT_FALSE(decide_keyframe(in, o).make);

  in = quiet();
  in.camera_tracks_surviving[1] = 44;  // < 0.3 * 150
  EXPECT_EQ(decide_keyframe(in, o).reason, KeyframeReason::kCameraLost);
  in.camera_tracks_at_keyframe[1] = 10;  // a camera that had little to lose does not count
  in.camera_tracks_surviving[1] = 0;
  EXPECT_FALSE(decide_keyframe(in, o).make);

  in = quiet();
  in.mean_parallax_px = 10.5;
  const KeyframeDecision d = decide_keyframe(in, o);
  EXPECT_TRUE(d.make);
  EXPECT_EQ(d.reason, KeyframeReason::kParallax);
  EXPECT_STREQ(keyframe_reason_name(d.reason), "parallax");
}

TEST(KeyframePolicy, NotTwiceInARowUnlessTrackingIsWeak) {
  const KeyframePolicyOptions o;
  KeyframePolicyInput in = quiet();
  in.mean_parallax_px = 50.0;
  in.frames_since_keyframe = 1;
  EXPECT_FALSE(decide_keyframe(in, o).make);
  in.frames_since_keyframe = 2;
  EXPECT_TRUE(decide_keyframe(in, o).make);
  in.frames_since_keyframe = 1;
  in.tracked_map_points = 40;  // weak: below weak_tracking_inliers
  EXPECT_TRUE(decide_keyframe(in, o).make);
}

TEST(KeyframePolicy, RotationDoesNotCountAsParallax) {
  const Rig rig = make_rig3_fisheye();
  const CameraModel& m = rig.model(0);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.05, -0.1, 0.02));
  std::vector<Eigen::Vector2f> kf, cur;
  for (int v = 120; v <= 360; v += 40) {
    for (int u = 160; u <= 480; u += 40) {
      Eigen::Vector3d f;
      Eigen::Vector2d uv;
      ASSERT_TRUE(m.unproject(Eigen::Vector2d(u, v), &f));
      ASSERT_TRUE(m.project(R * f, &uv));
      kf.emplace_back(u, v);
      cur.push_back(uv.cast<float>() + Eigen::Vector2f(3.0f, 4.0f));  // plus 5 px of true parallax
    }
  }
  int used = 0;
  EXPECT_NEAR(mean_rotation_compensated_parallax(m, R, kf, cur, &used), 5.0, 1e-3);
  EXPECT_EQ(used, static_cast<int>(kf.size()));
  // Without compensation the rotation would look like tens of pixels of parallax.
  EXPECT_GT(mean_rotation_compensated_parallax(m, Eigen::Matrix3d::Identity(), kf, cur, &used),
            15.0);
  EXPECT_EQ(mean_rotation_compensated_parallax(m, R, {}, {}, &used), 0.0);
  EXPECT_EQ(used, 0);
}

}  // namespace
}  // namespace geoflow
