// The system's small parts: quantiles and series summaries, the progress line, the stats JSON
// keys, defaults scaled to the rig, and the sensor mode of each rig.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "common/error.h"
#include "io/config.h"
#include "sim/rig_presets.h"
#include "sim/sequence_presets.h"
#include "system/progress_reporter.h"
#include "system/rig_defaults.h"
#include "system/run_stats.h"
#include "system/sensor_setup.h"
#include "system/system.h"
#include "system/timing_stats.h"

namespace geoflow {
namespace {

TEST(Quantile, KnownValues) {
  EXPECT_DOUBLE_EQ(quantile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(quantile({3.0}, 0.95), 3.0);
  EXPECT_DOUBLE_EQ(quantile({4.0, 1.0, 3.0, 2.0}, 0.5), 2.5);  // mean of the middle two
  EXPECT_DOUBLE_EQ(quantile({5.0, 1.0, 3.0}, 0.5), 3.0);
  std::vector<double> v;
  for (int i = 0; i <= 100; ++i) v.push_back(100 - i);  // 0..100 reversed
  EXPECT_DOUBLE_EQ(quantile(v, 0.95), 95.0);
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 100.0);
  EXPECT_DOUBLE_EQ(quantile({0.0, 10.0}, 0.25), 2.5);  // interpolated
}

TEST(Series, Summary) {
  Series s;
  EXPECT_EQ(s.summary().count, 0u);
  for (double x : {2.0, 8.0, 4.0, 6.0}) s.add(x);
  const SeriesSummary m = s.summary();
  EXPECT_EQ(m.count, 4u);
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_DOUBLE_EQ(m.median, 5.0);
  EXPECT_DOUBLE_EQ(m.min, 2.0);
  EXPECT_DOUBLE_EQ(m.max, 8.0);
  EXPECT_DOUBLE_EQ(m.total, 20.0);
  EXPECT_NEAR(m.p95, 7.7, 1e-12);  // 6 + 0.85 * 2
  EXPECT_EQ(s.values()[1], 8.0);    // insertion order kept
}

TEST(ProgressReporter, BarLine) {
  ProgressSnapshot s;
  s.frame = 50;
  s.keyframes = 7;
  s.points = 1234;
  s.losses = 1;
  s.status = "tracking";
  const std::string bar = ProgressReporter::format_bar(s, 100, 25.0, 10);
  EXPECT_EQ(bar.substr(0, 12), "[#####.....]");
  EXPECT_NE(bar.find("50/100  50%"), std::string::npos) << bar;
  EXPECT_NE(bar.find("25.0 frames/s"), std::string::npos) << bar;
  EXPECT_NE(bar.find("KF 7"), std::string::npos);
  EXPECT_NE(bar.find("points 1234"), std::string::npos);
  EXPECT_NE(bar.find("tracking"), std::string::npos);
  s.frame = 100;
  EXPECT_EQ(ProgressReporter::format_bar(s, 100, 1.0, 4).substr(0, 6), "[####]");
  EXPECT_EQ(ProgressReporter::format_bar(s, 0, 1.0, 4).substr(0, 9), "frame 100");
}

TEST(ProgressReporter, PlainLinesAtTenPercentSteps) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressReporter p(100, ProgressReporter::Style::kLines, f, 1e9);
    ProgressSnapshot s;
    int due = 0;
    for (std::size_t i = 1; i <= 100; ++i) {
      s.frame = i;
      due += p.due(i) ? 1 : 0;  // exactly the updates that draw
      p.update(s);
    }
    EXPECT_EQ(due, 11);
    p.finish(s);
  }
  std::rewind(f);
  int lines = 0;
  char buffer[512];
  bool carriage_return = false;
  while (std::fgets(buffer, sizeof(buffer), f)) {
    ++lines;
    if (std::string(buffer).find('\r') != std::string::npos) carriage_return = true;
  }
  std::fclose(f);
  // The first update and one per decile reached (10..100 %); finish() repeats no line.
  EXPECT_EQ(lines, 11);
  EXPECT_FALSE(carriage_return);
}

TEST(ProgressReporter, SilentWritesNothing) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressReporter p(10, ProgressReporter::Style::kSilent, f);
  EXPECT_FALSE(p.due(1));
  ProgressSnapshot s;
  s.frame = 10;
  p.update(s);
  p.finish(s);
  EXPECT_EQ(std::ftell(f), 0);
  std::fclose(f);
}

TEST(RunStats, JsonHasTheDocumentedKeys) {
  RunStats stats;
  stats.mode = "3-camera-inertial";
  stats.camera_names = {"cam0", "cam1", "cam2"};
  stats.frames = 10;
  stats.wall_s = 2.0;
  stats.tracked_features.resize(3);
  stats.tracked_points.resize(3);
  for (int i = 0; i < 10; ++i) {
    stats.stage_ms["frame"].add(10.0 + i);
    stats.stage_ms["stage1"].add(1.0);
    stats.tracked_features[0].add(100 + i);
  }
  stats.status_counts["tracking"] = 10;
  const nlohmann::json j = to_json(stats);
  for (const char* key : {"mode", "deterministic", "cameras", "frames", "frames_with_pose", "frames_lost",
                          "tracking_losses", "maps", "keyframes", "keyframes_created", "points", "wall_s",
                          "frames_per_second", "stages", "ms_per_frame", "tracked_features", "tracked_points",
                          "status_counts", "tracking_cpu_per_minute", "tracking_stage_cpu_per_minute",
                          "keyframes_per_minute", "points_per_minute"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const std::string& stage : stage_names()) {
    ASSERT_TRUE(j["stages"].contains(stage)) << stage;
    for (const char* key : {"count", "mean_ms", "median_ms", "p95_ms", "max_ms", "total_ms"}) {
      EXPECT_TRUE(j["stages"][stage].contains(key)) << stage << "." << key;
    }
  }
  EXPECT_DOUBLE_EQ(j["frames_per_second"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(j["ms_per_frame"]["median_ms"].get<double>(), 14.5);
  EXPECT_EQ(j["stages"]["stage1"]["count"].get<int>(), 10);
  EXPECT_EQ(j["stages"]["local_ba"]["count"].get<int>(), 0);
  ASSERT_EQ(j["tracked_features"].size(), 3u);
  EXPECT_EQ(j["tracked_features"][0]["camera"], "cam0");
  EXPECT_DOUBLE_EQ(j["tracked_features"][0]["median"].get<double>(), 104.5);
  EXPECT_EQ(j["status_counts"]["tracking"].get<int>(), 10);
  const std::string summary = format_summary(stats);
  EXPECT_NE(summary.find("frames 10"), std::string::npos) << summary;
  EXPECT_NE(summary.find("cam2"), std::string::npos) << summary;
}

TEST(RigDefaults, EurocSizedRigKeepsTheDefaults) {
  const SystemConfig base = default_system_config();
  std::vector<std::string> notes;
  const SystemConfig c = adapt_config_to_rig(base, make_mono_pinhole_rig(), &notes);
  EXPECT_EQ(c.features.pyramid_levels, 8);
  EXPECT_EQ(c.features.max_keypoints_per_camera, 500);
  EXPECT_EQ(c.tracking.klt_window, 21);
  EXPECT_NEAR(c.tracking.search_radius_px, 15.0, 1.0);
  EXPECT_NEAR(c.mapping.keyframe_parallax_px, 10.0, 1.0);
  EXPECT_NO_THROW(validate_system_config(c));
}

TEST(RigDefaults, SmallFisheyeImagesScaleDown) {
  const SystemConfig base = default_system_config();
  std::vector<std::string> notes;
  const Rig rig = scale_rig(make_rig3_fisheye(), 0.5);  // 320x240, f ~ 95 px
  const SystemConfig c = adapt_config_to_rig(base, rig, &notes);
  EXPECT_LT(c.features.pyramid_levels, 8);
  EXPECT_GE(c.features.pyramid_levels, 3);
  EXPECT_LT(c.features.max_keypoints_per_camera, 500);
  EXPECT_GE(c.features.max_keypoints_per_camera, 200);
  EXPECT_EQ(c.tracking.klt_window, 5);  // 21 px x 95 / 460, odd: the same angle as at EuRoC
  EXPECT_GE(c.tracking.search_radius_px, 8.0);
  EXPECT_LT(c.mapping.keyframe_parallax_px, 10.0);
  EXPECT_FALSE(notes.empty());
  EXPECT_NO_THROW(validate_system_config(c));
}

TEST(RigDefaults, OptionsFromTheFileAreKept) {
  const SystemConfig base = parse_system_config("tracking:\n  klt_window: 31\nfeatures:\n  pyramid_levels: 8\n", "t");
  const SystemConfig c = adapt_config_to_rig(base, scale_rig(make_rig3_fisheye(), 0.5));
  EXPECT_EQ(c.tracking.klt_window, 31);
  EXPECT_EQ(c.features.pyramid_levels, 8);
  EXPECT_LT(c.features.max_keypoints_per_camera, 500);  // not in the file: derived
}

TEST(SensorSetup, ModesOfTheStandardRigs) {
  const SystemConfig c = default_system_config();
  const SensorSetup mono = determine_sensor_setup(make_mono_pinhole_rig(), true, false, c);
  EXPECT_EQ(mono.mode_name(), "monocular-inertial");
  EXPECT_FALSE(mono.metric_from_vision());
  const SensorSetup stereo = determine_sensor_setup(make_stereo_pinhole_rig(), true, false, c);
  EXPECT_EQ(stereo.mode_name(), "stereo-inertial");
  ASSERT_EQ(stereo.overlapping_pairs.size(), 1u);
  EXPECT_TRUE(stereo.metric_from_vision());
  const SensorSetup rig3 = determine_sensor_setup(make_rig3_fisheye(), true, false, c);
  EXPECT_EQ(rig3.mode_name(), "3-camera-inertial");
  const SensorSetup rig5 = determine_sensor_setup(make_rig5_pinhole(), true, false, c);
  EXPECT_EQ(rig5.mode_name(), "5-camera-inertial");
  EXPECT_TRUE(rig5.metric_from_vision());  // the front stereo pair
  SystemConfig no_imu = c;
  no_imu.imu.use_imu = false;
  EXPECT_EQ(determine_sensor_setup(make_rig3_fisheye(), true, false, no_imu).mode_name(), "3-camera");
  EXPECT_EQ(determine_sensor_setup(make_mono_pinhole_rig(), false, false, c).mode_name(), "monocular");
  const SensorSetup rgbd = determine_sensor_setup(make_mono_pinhole_rig(), true, true, c);
  EXPECT_EQ(rgbd.mode_name(), "rgbd-inertial");
  EXPECT_TRUE(rgbd.metric_from_vision());
  SystemConfig no_depth = c;
  no_depth.depth.use_depth = false;
  EXPECT_EQ(determine_sensor_setup(make_mono_pinhole_rig(), false, true, no_depth).mode_name(), "monocular");
  EXPECT_THROW(determine_sensor_setup(Rig(), true, false, c), Error);
}

TEST(FirstCameras, SelectsAPrefix) {
  const Rig rig = make_rig5_pinhole();
  EXPECT_EQ(first_cameras(rig, 0).size(), 5u);
  const Rig two = first_cameras(rig, 2);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two.camera(1).name, rig.camera(1).name);
  EXPECT_THROW(first_cameras(rig, 6), Error);
}

}  // namespace
}  // namespace geoflow
