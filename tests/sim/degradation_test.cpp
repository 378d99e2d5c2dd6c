#include "sim/degradation.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.h"
#include "camera/camera_factory.h"
#include "io/euroc_reader.h"
#include "sim/rig_presets.h"
#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"

namespace geoflow {
namespace {
namespace fs = std::filesystem;

constexpr int64_t kS = 1000000000;

DegradationSchedule no_drift() {
  DegradationSchedule d;
  d.drift_amplitude = 0.0;
  return d;
}

TEST(DegradationSchedule, DriftIsSmallSmoothAndPerCamera) {
  DegradationSchedule d;
  d.drift_amplitude = 0.03;
  d.seed = 4;
  double min_gain = 10, max_gain = 0;
  for (int64_t t = 0; t < 20 * kS; t += kS / 10) {
    const double g = d.lighting(0, kSimEpochNs + t).gain;
    min_gain = std::min(min_gain, g);
    max_gain = std::max(max_gain, g);
    EXPECT_NEAR(d.lighting(0, kSimEpochNs + t + kS / 100).gain, g, 0.03 * 2 * M_PI / 9.0 * 0.01 + 1e-9);
  }
  EXPECT_NEAR(min_gain, 0.97, 0.005);
  EXPECT_NEAR(max_gain, 1.03, 0.005);
  EXPECT_NE(d.lighting(0, kSimEpochNs).gain, d.lighting(1, kSimEpochNs).gain);
}

TEST(DegradationSchedule, RampsSuddenChangesAndTheirEnd) {
  DegradationSchedule d = no_drift();
  d.base_lighting.gain = 0.8;
  IlluminationChange ramp;
  ramp.camera = -1;
  ramp.start_ns = 10 * kS;
  ramp.ramp_end_ns = 20 * kS;
  ramp.until_ns = 30 * kS;
  ramp.gain = 0.5;
  ramp.offset = 10.0;
  d.illumination_changes.push_back(ramp);
  IlluminationChange sudden;
  sudden.camera = 2;
  sudden.start_ns = sudden.ramp_end_ns = 15 * kS;
  sudden.gamma = 2.0;
  d.illumination_changes.push_back(sudden);

  EXPECT_DOUBLE_EQ(d.lighting(0, 5 * kS).gain, 0.8);
  EXPECT_DOUBLE_EQ(d.lighting(0, 15 * kS).gain, 0.8 * 0.75);  // half way down the ramp
  EXPECT_DOUBLE_EQ(d.lighting(0, 15 * kS).offset, 5.0);
  EXPECT_DOUBLE_EQ(d.lighting(1, 25 * kS).gain, 0.8 * 0.5);
  EXPECT_DOUBLE_EQ(d.lighting(1, 30 * kS).gain, 0.8);          // over
  EXPECT_DOUBLE_EQ(d.lighting(2, 15 * kS - 1).gamma, 1.0);
  EXPECT_DOUBLE_EQ(d.lighting(2, 15 * kS).gamma, 2.0);         // sudden
  EXPECT_DOUBLE_EQ(d.lighting(2, 100 * kS).gamma, 2.0);        // and it stays
  EXPECT_DOUBLE_EQ(d.lighting(1, 100 * kS).gamma, 1.0);        // only camera 2
}

TEST(DegradationSchedule, OutagesBlackOrOccludeOnlyTheirCameraAndInterval) {
  DegradationSchedule d = no_drift();
  d.outages.push_back({1, 10 * kS, 20 * kS, OutageKind::kBlack});
  d.outages.push_back({0, 10 * kS, 20 * kS, OutageKind::kOccluded});
  EXPECT_TRUE(d.lighting(1, 10 * kS).black);
  EXPECT_TRUE(d.lighting(1, 20 * kS - 1).black);
  EXPECT_FALSE(d.lighting(1, 20 * kS).black);
  EXPECT_FALSE(d.lighting(1, 10 * kS - 1).black);
  EXPECT_FALSE(d.lighting(0, 15 * kS).black);
  ASSERT_NE(d.outage(0, 15 * kS), nullptr);
  EXPECT_EQ(d.outage(2, 15 * kS), nullptr);

  cv::Mat image(120, 160, CV_8UC1, cv::Scalar(200));
  image(cv::Rect(0, 0, 10, 10)).setTo(0);  // like the outside of a fisheye circle
  cv::Mat occluded = image.clone();
  d.apply_occlusion(0, 15 * kS, &occluded);
  const double dark_fraction = cv::countNonZero(occluded < 60) / static_cast<double>(occluded.total());
  EXPECT_GT(dark_fraction, 0.25);
  EXPECT_LT(dark_fraction, 0.85);
  EXPECT_EQ(cv::countNonZero(occluded(cv::Rect(0, 0, 10, 10))), 0);
  cv::Mat untouched = image.clone();
  d.apply_occlusion(0, 25 * kS, &untouched);
  EXPECT_EQ(cv::norm(untouched, image, cv::NORM_INF), 0.0);
  d.apply_occlusion(2, 15 * kS, &untouched);
  EXPECT_EQ(cv::norm(untouched, image, cv::NORM_INF), 0.0);
  EXPECT_THROW(occlude_image(nullptr, 0.5, 1), Error);
}

TEST(Degradation, WallsBecomeLowTexture) {
  World w = make_room_world(2);
  const int changed = make_walls_low_texture(&w);
  EXPECT_EQ(changed, static_cast<int>(quads_of_kind(w, QuadKind::kWall).size()));
  for (const TexturedQuad& q : w.quads) EXPECT_EQ(q.low_texture, q.kind == QuadKind::kWall);
  EXPECT_EQ(make_walls_low_texture(&w), 0);
}

TEST(Degradation, BlackoutCameraIsBlackInItsIntervalOnDisk) {
  SequenceOptions o;
  o.seconds = 3.0;
  o.camera_rate_hz = 10.0;
  o.image_scale = 0.25;
  o.texels_per_metre = 60.0;
  const SequenceSpec spec = make_sequence_preset("room-rig3-blackout", o);
  ASSERT_EQ(spec.degradations.outages.size(), 1u);
  const CameraOutage& outage = spec.degradations.outages.front();
  EXPECT_EQ(outage.camera, 1);
  EXPECT_EQ(outage.end_ns - outage.start_ns, 1 * kS);  // a third of 3 s, centred
  EXPECT_EQ(outage.start_ns, kSimEpochNs + kS);
  const fs::path dir = fs::temp_directory_path() / ("geoflow_blackout_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  render_sequence(spec, dir.string());
  EurocReader reader(dir.string());
  MultiFrame f;
  int black_frames = 0;
  while (reader.next(&f)) {
    const bool in = f.t_ns >= outage.start_ns && f.t_ns < outage.end_ns;
    black_frames += in;
    EXPECT_EQ(cv::countNonZero(f.images[1]) == 0, in) << (f.t_ns - kSimEpochNs);
    EXPECT_GT(cv::countNonZero(f.images[0]), 1000);
    EXPECT_GT(cv::countNonZero(f.images[2]), 1000);
  }
  EXPECT_EQ(black_frames, 10);
  fs::remove_all(dir);
}

TEST(Degradation, LongSequencesBlackOutTenSeconds) {
  SequenceOptions o;
  o.seconds = 60.0;
  const SequenceSpec spec = make_sequence_preset("room-rig3-blackout", o);
  const CameraOutage& outage = spec.degradations.outages.at(0);
  EXPECT_EQ(outage.end_ns - outage.start_ns, 10 * kS);
  EXPECT_EQ(outage.start_ns, kSimEpochNs + 25 * kS);
}

// Auto-exposure: the gain holds between steps and jumps by 15-30 % (up below 1, down above)
// every period; a rendered view's mean brightness jumps by the same factor.
TEST(DegradationSchedule, AutoExposureStepsJumpAndHold) {
  DegradationSchedule d = no_drift();
  const int64_t start = kSimEpochNs, end = kSimEpochNs + 11 * kS;
  add_auto_exposure_steps(&d, start, end, 2.0, 0.3, 5);
  ASSERT_EQ(d.illumination_changes.size(), 5u);  // at 2, 4, 6, 8, 10 s
  EXPECT_DOUBLE_EQ(d.lighting(0, start + kS).gain, 1.0);
  double before = 1.0;
  for (int k = 1; k <= 5; ++k) {
    const int64_t t = start + 2 * k * kS;
    EXPECT_DOUBLE_EQ(d.lighting(0, t - 1).gain, before) << k;
    const double after = d.lighting(0, t).gain;
    EXPECT_DOUBLE_EQ(d.lighting(2, t + kS).gain, after);  // held, and for every camera
    const double jump = after / before;
    EXPECT_TRUE((jump > 1.149 && jump < 1.301) || (jump < 1.0 / 1.149 && jump > 1.0 / 1.301)) << k << ": " << jump;
    EXPECT_EQ(jump > 1.0, before < 1.0) << k;
    before = after;
  }
  EXPECT_THROW(add_auto_exposure_steps(&d, start, end, 0.0, 0.3, 1), Error);
  EXPECT_THROW(add_auto_exposure_steps(&d, start, end, 2.0, 1.0, 1), Error);

  const World world = make_room_world(2);
  TextureOptions texture_options;
  texture_options.texels_per_metre = 100.0;
  const SceneTextures textures(world, texture_options);
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 120, 90, {80.0, 80.0, 59.5, 44.5}, {}),
                  SE3(camera_mount_rotation(0.0, 0.0), Eigen::Vector3d::Zero())});
  RenderOptions render_options;
  render_options.sensor_noise_sigma = 0.0;
  const RigRenderer renderer(world, textures, rig, render_options);
  const SE3 pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 1.5));
  const int64_t step = start + 2 * kS;
  const double mean_before = cv::mean(renderer.render(0, pose, d.lighting(0, step - 1), 1).image)[0];
  const double mean_after = cv::mean(renderer.render(0, pose, d.lighting(0, step), 1).image)[0];
  EXPECT_NEAR(mean_after / mean_before, d.lighting(0, step).gain / d.lighting(0, step - 1).gain, 0.03);
}

TEST(DegradationSchedule, RealSensorPresetsStepTheirExposure) {
  SequenceOptions o;
  o.seconds = 6.0;
  for (const char* name : {"room-rgbd-kinect", "room-stereo-rolling-shutter", "street-stereo-10hz"}) {
    const SequenceSpec spec = make_sequence_preset(name, o);
    EXPECT_EQ(spec.degradations.illumination_changes.size(), 2u) << name;  // at 2 and 4 s
    const double g1 = spec.degradations.lighting(0, kSimEpochNs + 2 * kS - 1).gain;
    const double g2 = spec.degradations.lighting(0, kSimEpochNs + 2 * kS).gain;
    EXPECT_GT(std::abs(g2 / g1 - 1.0), 0.12) << name;
  }
}

}  // namespace
}  // namespace geoflow
