#include "sim/degradation.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.h"
#include "io/euroc_reader.h"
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

}  // namespace
}  // namespace geoflow
