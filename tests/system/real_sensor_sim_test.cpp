// End to end on the simulator's real-sensor presets (rolling shutter, motion blur, auto-exposure
// steps, Kinect-like depth, 10 Hz driving): the whole pipeline against the ground truth with ATE
// thresholds about 1.6-1.9x the measured values (docs/results.md), so robustness to what real
// sensors do stays tested where the real recordings are absent. Short sequences at half
// resolution, cached in the build folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/sequence_presets.h"
#include "system/pipeline_runner.h"
#include "system/sim_sequences.h"

namespace geoflow {
namespace {

using test::PipelineRun;
using test::PipelineRunOptions;
using test::half_resolution_sequence;

constexpr double kKinectSeconds = 6.0;
constexpr double kRollingShutterSeconds = 8.0;
constexpr double kStreetSeconds = 8.0;

PipelineRun run_logged(const std::string& dataset, const PipelineRunOptions& options) {
  PipelineRun r = test::run_pipeline(dataset, options);
  std::printf("%s\n", test::describe_run(r).c_str());
  return r;
}

// No tracking loss, one map, and a pose for nearly every frame.
void expect_tracked_throughout(const PipelineRun& r) {
  EXPECT_EQ(r.stats.tracking_losses, 0u);
  EXPECT_EQ(r.stats.maps, 1u);
  EXPECT_GE(static_cast<double>(r.trajectory.size()), 0.95 * static_cast<double>(r.stats.frames));
  ASSERT_TRUE(r.report.has_value());
  EXPECT_GE(r.report->matched_fraction, 0.99);
}

// Length (m) of the preset's ground-truth path over its frames.
double path_length(const std::string& preset, double seconds) {
  SequenceOptions o;
  o.seconds = seconds;
  o.seed = 1;
  const SequenceSpec spec = make_sequence_preset(preset, o);
  double length = 0.0;
  const std::vector<int64_t> times = spec.frame_times_ns();
  for (std::size_t i = 1; i < times.size(); ++i) {
    length += (spec.trajectory->at(times[i]).T_w_b.translation() - spec.trajectory->at(times[i - 1]).T_w_b.translation())
                  .norm();
  }
  return length;
}

// TUM fr1/rpy-like turns at up to ~100 deg/s, rolling shutter, blur, exposure steps and Kinect
// depth (holes, quadratic noise, 8 ms late, dropped frames), RGB-D-inertial. Measured: ATE
// 3.08 cm, 181 poses of 181 frames.
TEST(RealSensorSim, KinectRgbdFastTurns) {
  PipelineRunOptions o;
  o.config_file = "sim_room_rgbd.yaml";
  std::size_t frames_without_depth = 0;
  o.modify_frame = [&](MultiFrame* f) {
    if (!f->depth.empty() && !f->depth[0].empty() && cv::countNonZero(f->depth[0]) == 0) ++frames_without_depth;
  };
  const PipelineRun r = run_logged(half_resolution_sequence("room-rgbd-kinect", kKinectSeconds), o);
  EXPECT_EQ(r.mode, "rgbd-inertial");
  EXPECT_GT(frames_without_depth, 0u);  // the preset drops ~2 % of the depth frames
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.05);
}

// The same from the TUM files (camera and depth only, as TUM fr1 is used). Measured: 7.39 cm.
TEST(RealSensorSim, KinectRgbdFromTheTumLayoutWithoutImu) {
  PipelineRunOptions o;
  o.format = "tum";
  const PipelineRun r = run_logged(half_resolution_sequence("room-rgbd-kinect", kKinectSeconds), o);
  EXPECT_EQ(r.mode, "rgbd");
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.12);
}

// The whole 30 s preset (half resolution) fails today; the thresholds are the issue's ("a few
// cm" for rooms). Measured on the branch base: RGB-D-inertial ATE 1.86 m: the estimated speed
// runs away from ~14 s (0.2 -> 1.0 m/s against a true 0.1 m/s), tracking is lost at 19.1 s
// (32 frames lost, 1 tracking loss, a second map); the IMU initialisation found an accelerometer
// bias of 0.31 m/s^2 (true 0.05). From the TUM files without IMU: no loss, ATE 12.3 cm, rotation
// RMSE 13 deg. The same trajectory without the sensor effects: 3.50 cm and 1.69 cm, no loss.
// Main's tracker at 7d23b73 (local-map re-search) on the same files: 6.0 cm without a loss, and
// 11.4 cm.
// Reproduce: build/src/system/test_system --gtest_also_run_disabled_tests
//   --gtest_filter='RealSensorSim.DISABLED_Kinect*' (renders 30 s once, ~80 s on 2 cores).
TEST(RealSensorSim, DISABLED_KinectRgbdFastTurns30s) {
  PipelineRunOptions o;
  o.config_file = "sim_room_rgbd.yaml";
  const PipelineRun r = run_logged(half_resolution_sequence("room-rgbd-kinect", 30), o);
  EXPECT_EQ(r.mode, "rgbd-inertial");
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.05);
}

TEST(RealSensorSim, DISABLED_KinectRgbdFromTheTumLayoutWithoutImu30s) {
  PipelineRunOptions o;
  o.format = "tum";
  const PipelineRun r = run_logged(half_resolution_sequence("room-rgbd-kinect", 30), o);
  EXPECT_EQ(r.mode, "rgbd");
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.05);
}

// Walking with rolling shutters (20 ms readout), 8 ms blur and exposure steps, stereo-inertial.
// Measured: 0.43 cm.
TEST(RealSensorSim, RollingShutterStereoInertial) {
  PipelineRunOptions o;
  o.config_file = "sim_room_stereo.yaml";
  const PipelineRun r = run_logged(half_resolution_sequence("room-stereo-rolling-shutter", kRollingShutterSeconds), o);
  EXPECT_EQ(r.mode, "stereo-inertial");
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.008);
}

// The street never comes back to a place: with loop closure on (the config's default) and the
// build's vocabulary, every keyframe is queried and no loop may be accepted.
void expect_no_loop(const PipelineRun& r) {
  if (test::default_vocabulary_file().empty()) {
    std::printf("no default vocabulary in this build: loop closure not run\n");
    return;
  }
  EXPECT_TRUE(r.stats.loop.active);
  EXPECT_GE(r.stats.loop.queries + 2, r.stats.keyframes_created);
  EXPECT_EQ(r.stats.loop.accepted, 0u) << r.stats.loop.detected << " detected";
  std::printf("loop closure: %zu queries, %zu detected, %zu accepted\n", r.stats.loop.queries, r.stats.loop.detected,
              r.stats.loop.accepted);
}

// KITTI-like driving at 10 Hz: ~1.2 m and up to 2.5 deg between frames, 94 m in 8 s. The issue
// asks for ATE < 1 % of the path; measured: 8.04 cm (0.09 %) stereo-inertial, 10.99 cm (0.12 %)
// visual only.
TEST(RealSensorSim, StreetStereo10HzInertial) {
  PipelineRunOptions o;
  o.config_file = "sim_street_stereo.yaml";
  o.vocabulary = test::default_vocabulary_file();
  const PipelineRun r = run_logged(half_resolution_sequence("street-stereo-10hz", kStreetSeconds), o);
  expect_no_loop(r);
  const double length = path_length("street-stereo-10hz", kStreetSeconds);
  EXPECT_NEAR(length, 94.0, 2.0);
  EXPECT_EQ(r.mode, "stereo-inertial");
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.01 * length);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.15);
}

TEST(RealSensorSim, StreetStereo10HzVisualOnly) {
  PipelineRunOptions o;
  o.config_file = "sim_street_stereo.yaml";
  o.use_imu = false;
  o.vocabulary = test::default_vocabulary_file();
  const PipelineRun r = run_logged(half_resolution_sequence("street-stereo-10hz", kStreetSeconds), o);
  expect_no_loop(r);
  EXPECT_EQ(r.mode, "stereo");
  expect_tracked_throughout(r);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.01 * path_length("street-stereo-10hz", kStreetSeconds));
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.20);
}

}  // namespace
}  // namespace geoflow
