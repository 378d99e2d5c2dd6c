#include "tracking/tracking_options.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "geometry/so3.h"
#include "tracking/motion_model.h"

namespace geoflow {
namespace {

TEST(TrackingOptions, DefaultsAreValidAndBadValuesAreNamed) {
  EXPECT_NO_THROW(validate_tracking_options(TrackingOptions()));
  auto expect_named = [](TrackingOptions o, const std::string& name) {
    try {
      validate_tracking_options(o);
      ADD_FAILURE() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  TrackingOptions o;
  o.klt_window = 8;
  expect_named(o, "klt_window");
  o = TrackingOptions();
  o.detect_below_ratio = 0.0;
  expect_named(o, "detect_below_ratio");
  o = TrackingOptions();
  o.stage2_min_tracks = 5;
  expect_named(o, "stage2_min_tracks");
  o = TrackingOptions();
  o.keyframe.max_interval_s = -1.0;
  expect_named(o, "keyframe.max_interval_s");
  o = TrackingOptions();
  o.epipolar_threshold_deg = 0.0;
  expect_named(o, "epipolar_threshold_deg");
  o = TrackingOptions();
  o.anchor_max_scale = 1.0;
  expect_named(o, "anchor_max_scale");
  o = TrackingOptions();
  o.anchor_half_size = 1;
  expect_named(o, "anchor_half_size");
}

TEST(TrackingOptions, TakenFromTheSystemConfiguration) {
  SystemConfig c = default_system_config();
  c.tracking.klt_window = 15;
  c.tracking.search_radius_px = 9.0;
  c.tracking.min_tracked_total = 42;
  c.tracking.max_tracks_per_camera = 250;
  c.tracking.reattach_below_ratio = 0.4;
  c.mapping.keyframe_parallax_px = 17.0;
  c.mapping.keyframe_max_interval_s = 0.25;
  c.mapping.local_window_size = 7;
  c.imu.use_imu = false;
  c.run.seed = 1234;
  c.tracking.anchor_alignment = false;
  const TrackingOptions o = tracking_options_from_config(c);
  EXPECT_FALSE(o.anchor_alignment);
  EXPECT_EQ(o.anchor_half_size, 7);  // half the flow window
  c.tracking.klt_window = 5;
  EXPECT_EQ(tracking_options_from_config(c).anchor_half_size, 4);
  EXPECT_EQ(o.klt_window, 15);
  EXPECT_EQ(o.search_radius_px, 9.0);
  EXPECT_EQ(o.min_tracked_total, 42);
  EXPECT_EQ(o.max_tracks_per_camera, 250);
  EXPECT_EQ(o.reattach_below_ratio, 0.4);
  EXPECT_EQ(o.keyframe.parallax_px, 17.0);
  EXPECT_EQ(o.keyframe.max_interval_s, 0.25);
  EXPECT_EQ(o.local_map_keyframes, 7);
  EXPECT_FALSE(o.use_imu);
  EXPECT_EQ(o.seed, 1234u);
}

TEST(MotionModel, ConstantVelocityContinuesTheLastMotion) {
  const SE3 a(so3_exp(Eigen::Vector3d(0.0, 0.0, 0.1)), Eigen::Vector3d(1.0, 0.0, 0.0));
  const SE3 step(so3_exp(Eigen::Vector3d(0.01, 0.0, 0.02)), Eigen::Vector3d(0.05, 0.01, 0.0));
  const SE3 b = a * step;
  const SE3 c = constant_velocity_prediction(a, 0, b, 50'000'000, 100'000'000);
  EXPECT_LT((c.matrix() - (b * step).matrix()).norm(), 1e-12);
  // Half the time, half the motion (on the manifold).
  const SE3 h = constant_velocity_prediction(a, 0, b, 50'000'000, 75'000'000);
  EXPECT_LT((h.matrix() - (b * SE3::exp(0.5 * step.log())).matrix()).norm(), 1e-12);
  EXPECT_LT((constant_velocity_prediction(b, 10, a, 10, 20).matrix() - a.matrix()).norm(), 1e-15);
  EXPECT_LT(
      (constant_velocity_estimate(a, 0, b, 50'000'000) - (b.translation() - a.translation()) / 0.05)
          .norm(),
      1e-12);
}

TEST(MotionModel, GyroRotationIntegratesRateMinusBias) {
  ImuSamples s;
  const Eigen::Vector3d w(0.2, -0.1, 0.5), bias(0.01, 0.02, -0.03);
  for (int i = 0; i <= 20; ++i) {
    ImuSample x;
    x.t_ns = i * 5'000'000;
    x.gyro = w + bias;
    s.push_back(x);
  }
  const Eigen::Matrix3d R = gyro_rotation(s, 10'000'000, 60'000'000, bias);
  EXPECT_LT((R - so3_exp(w * 0.05)).norm(), 1e-12);
  EXPECT_THROW(gyro_rotation(s, 0, 500'000'000, bias), Error);
}

}  // namespace
}  // namespace geoflow
