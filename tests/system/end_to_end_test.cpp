// End to end on rendered simulator sequences (half resolution, 15-20 s, fixed seeds): every
// sensor mode against the ground truth with the ATE thresholds, a camera blackout, and
// bit-identical deterministic runs. Sequences are cached in the build folder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>

#include "io/trajectory.h"
#include "sim/sequence_presets.h"
#include "system/pipeline_runner.h"
#include "system/sim_sequences.h"

namespace geoflow {
namespace {

using test::PipelineRun;
using test::PipelineRunOptions;

PipelineRun run(const std::string& dataset, const std::string& config, bool deterministic = true) {
  PipelineRunOptions o;
  o.config_file = config;
  o.deterministic = deterministic;
  PipelineRun r = test::run_pipeline(dataset, o);
  std::printf("%s\n", test::describe_run(r).c_str());
  return r;
}

// The map is initialised within `seconds` of the start (20 Hz cameras; the simulated handheld
// motion rests for the first second) and every later frame has a pose.
void expect_initialised_within(const PipelineRun& r, double seconds) {
  ASSERT_TRUE(r.report.has_value());
  const std::size_t without_pose = r.stats.frames - r.trajectory.size();
  EXPECT_LE(static_cast<double>(without_pose), seconds * 20.0) << without_pose << " frames without a pose";
  EXPECT_EQ(r.stats.frames_with_pose, r.trajectory.size());
  EXPECT_GE(r.report->matched_fraction, 0.99);  // every pose has a ground-truth partner
}

TEST(EndToEnd, Rig3FisheyeNoLossAndCentimetreAte) {
  const PipelineRun r = run(test::half_resolution_sequence("room-rig3-fisheye", 15), "sim_room_rig3_fisheye.yaml");
  EXPECT_EQ(r.mode, "3-camera-inertial");
  expect_initialised_within(r, 2.5);
  EXPECT_EQ(r.stats.tracking_losses, 0u);
  EXPECT_EQ(r.stats.maps, 1u);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.03);
  EXPECT_GT(r.stats.keyframes, 5u);
}

TEST(EndToEnd, MonocularInertialScaleFromTheImu) {
  const PipelineRun r = run(test::half_resolution_sequence("room-mono", 20), "sim_room_mono.yaml");
  EXPECT_EQ(r.mode, "monocular-inertial");
  expect_initialised_within(r, 3.0);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_sim3.translation_m.rmse, 0.05);
  EXPECT_LT(std::abs(r.report->ate_sim3.S_gt_est.scale - 1.0), 0.02);
}

TEST(EndToEnd, StereoInertial) {
  const PipelineRun r = run(test::half_resolution_sequence("room-stereo", 15), "sim_room_stereo.yaml");
  EXPECT_EQ(r.mode, "stereo-inertial");
  expect_initialised_within(r, 2.5);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.03);
}

TEST(EndToEnd, FiveCameraInertial) {
  const PipelineRun r = run(test::half_resolution_sequence("rig5-pinhole", 15), "sim_rig5_pinhole.yaml");
  EXPECT_EQ(r.mode, "5-camera-inertial");
  expect_initialised_within(r, 2.5);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.03);
}

TEST(EndToEnd, BlackoutOfOneCameraKeepsTracking) {
  const PipelineRun r = run(test::half_resolution_sequence("room-rig3-blackout", 15), "sim_room_rig3_blackout.yaml");
  expect_initialised_within(r, 2.5);
  EXPECT_EQ(r.stats.tracking_losses, 0u);
  EXPECT_EQ(r.stats.maps, 1u);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.04);
  // cam1 really went black: its tracked features hit zero while the others kept theirs.
  ASSERT_EQ(r.stats.tracked_features.size(), 3u);
  EXPECT_EQ(r.stats.tracked_features[1].summary().min, 0.0);
  EXPECT_GT(r.stats.tracked_features[0].summary().min, 0.0);
}

TEST(EndToEnd, RgbdInertial) {
  const PipelineRun r = run(test::half_resolution_sequence("room-rgbd", 15), "sim_room_rgbd.yaml");
  EXPECT_EQ(r.mode, "rgbd-inertial");
  expect_initialised_within(r, 2.5);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.03);
}

TEST(EndToEnd, RgbdFromTheTumLayoutWithoutImu) {
  PipelineRunOptions o;
  o.format = "tum";
  o.max_frames = 150;
  PipelineRun r = test::run_pipeline(test::half_resolution_sequence("room-rgbd", 15), o);
  std::printf("%s\n", test::describe_run(r).c_str());
  EXPECT_EQ(r.mode, "rgbd");
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.05);
}

TEST(EndToEnd, StereoVisualOnly) {
  PipelineRunOptions o;
  o.config_file = "sim_room_stereo.yaml";
  o.use_imu = false;
  o.max_frames = 150;
  PipelineRun r = test::run_pipeline(test::half_resolution_sequence("room-stereo", 15), o);
  std::printf("%s\n", test::describe_run(r).c_str());
  EXPECT_EQ(r.mode, "stereo");
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.05);
}

TEST(EndToEnd, RealtimeModeTracksToo) {
  PipelineRunOptions o;
  o.config_file = "sim_room_stereo.yaml";
  o.deterministic = false;
  PipelineRun r = test::run_pipeline(test::half_resolution_sequence("room-stereo", 15), o);
  std::printf("%s\n", test::describe_run(r).c_str());
  EXPECT_FALSE(r.stats.deterministic);
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.05);
  EXPECT_GT(r.stats.stage_ms.at("local_mapping").size(), 0u);
}

// Every camera black for 2.5 s: the pose coasts on the IMU, then a new map starts once the
// images come back; no crash, no reset loop, and the trajectory goes on.
TEST(EndToEnd, TotalBlackoutCoastsThenStartsANewMap) {
  PipelineRunOptions o;
  o.config_file = "sim_room_stereo.yaml";
  const int64_t t0 = kSimEpochNs + 5'000'000'000LL, t1 = kSimEpochNs + 7'500'000'000LL;
  o.modify_frame = [&](MultiFrame* f) {
    if (f->t_ns < t0 || f->t_ns >= t1) return;
    for (cv::Mat& im : f->images) im = cv::Mat::zeros(im.size(), im.type());
  };
  const PipelineRun r = test::run_pipeline(test::half_resolution_sequence("room-stereo", 15), o);
  std::printf("%s\n", test::describe_run(r).c_str());
  EXPECT_EQ(r.stats.tracking_losses, 1u);
  EXPECT_EQ(r.stats.maps, 2u);
  EXPECT_GT(r.stats.status_counts.at("lost"), 0u);
  // Poses continue after the blackout (the new map is tied to the trajectory so far).
  ASSERT_FALSE(r.trajectory.empty());
  EXPECT_GT(r.trajectory.back().t_ns, t1 + 5'000'000'000LL);
  std::size_t after = 0;
  for (const StampedPose& p : r.trajectory) after += p.t_ns >= t1 ? 1 : 0;
  EXPECT_GT(after, 120u);  // most of the 7.5 s after it
  // Poses of consecutive frames never jump (no teleport within a map), and the new map joins
  // the old trajectory where the IMU carried it: the whole trajectory stays within 10 cm.
  for (std::size_t i = 1; i < r.trajectory.size(); ++i) {
    if (r.trajectory[i].t_ns - r.trajectory[i - 1].t_ns > 60'000'000) continue;  // the gap without a map
    const double step = (r.trajectory[i].T_w_b.translation() - r.trajectory[i - 1].T_w_b.translation()).norm();
    EXPECT_LT(step, 0.1) << "jump at " << r.trajectory[i].t_ns;
  }
  ASSERT_TRUE(r.report);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.10);
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(EndToEnd, DeterministicRunsAreBitIdentical) {
  const std::string dataset = test::half_resolution_sequence("room-rig3-fisheye", 15);
  PipelineRunOptions o;
  o.config_file = "sim_room_rig3_fisheye.yaml";
  o.max_frames = 120;
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string a = (dir / ("geoflow_det_a_" + std::to_string(::getpid()) + ".txt")).string();
  const std::string b = (dir / ("geoflow_det_b_" + std::to_string(::getpid()) + ".txt")).string();
  const PipelineRun first = test::run_pipeline(dataset, o);
  write_tum_trajectory(a, first.trajectory);
  const PipelineRun second = test::run_pipeline(dataset, o);
  write_tum_trajectory(b, second.trajectory);
  EXPECT_GT(first.trajectory.size(), 60u);
  EXPECT_EQ(first.stats.keyframes, second.stats.keyframes);
  EXPECT_EQ(first.stats.points, second.stats.points);
  const std::string ta = file_text(a), tb = file_text(b);
  EXPECT_FALSE(ta.empty());
  EXPECT_TRUE(ta == tb) << "deterministic runs differ";
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

}  // namespace
}  // namespace geoflow
