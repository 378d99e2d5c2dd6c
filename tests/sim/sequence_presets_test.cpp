#include "sim/sequence_presets.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "common/error.h"
#include "sim/preview.h"

namespace geoflow {
namespace {

TEST(SequencePresets, TheDocumentedPresetsExist) {
  const std::vector<std::string> names = sequence_preset_names();
  for (const char* want : {"room-mono", "room-stereo", "room-rig3-fisheye", "rig5-pinhole", "corridor-loop-rig3",
                           "room-rgbd", "room-rig3-blackout", "room-rig3-lighting"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
    EXPECT_FALSE(sequence_preset_description(want).empty());
  }
}

TEST(SequencePresets, UnknownPresetListsTheValidNames) {
  try {
    make_sequence_preset("room-octo");
    FAIL() << "no exception";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("room-octo"), std::string::npos);
    EXPECT_NE(msg.find("room-rig3-fisheye"), std::string::npos);
    EXPECT_NE(msg.find("corridor-loop-rig3"), std::string::npos);
  }
  EXPECT_THROW(sequence_preset_description("nope"), Error);
  SequenceOptions bad;
  bad.camera_rate_hz = -1.0;
  EXPECT_THROW(make_sequence_preset("room-mono", bad), Error);
  bad = SequenceOptions();
  bad.image_scale = -1.0;
  EXPECT_THROW(make_sequence_preset("room-mono", bad), Error);
}

TEST(SequencePresets, RigsWorldsAndOutputs) {
  SequenceOptions o;
  o.seconds = 5.0;
  struct Expect {
    const char* name;
    std::size_t cameras;
    const char* model;
  };
  for (const Expect& e : {Expect{"room-mono", 1, "pinhole-radtan"}, Expect{"room-stereo", 2, "pinhole-radtan"},
                          Expect{"room-rig3-fisheye", 3, "kannala-brandt"}, Expect{"rig5-pinhole", 5, "pinhole-radtan"},
                          Expect{"corridor-loop-rig3", 3, "kannala-brandt"}, Expect{"room-rgbd", 1, "pinhole-radtan"}}) {
    const SequenceSpec spec = make_sequence_preset(e.name, o);
    EXPECT_EQ(spec.rig.size(), e.cameras) << e.name;
    EXPECT_EQ(spec.rig.model(0).type_name(), e.model) << e.name;
    EXPECT_FALSE(spec.world.quads.empty());
    EXPECT_NEAR(spec.trajectory->duration_s(), 5.0, 1e-9);
  }
  const SequenceSpec rgbd = make_sequence_preset("room-rgbd", o);
  EXPECT_EQ(rgbd.depth_cameras, std::vector<int>{0});
  EXPECT_TRUE(rgbd.write_tum_layout);
  EXPECT_TRUE(rgbd.add_depth_noise);
  EXPECT_TRUE(make_sequence_preset("room-mono", o).depth_cameras.empty());
  // Corridor world is the big one; the default durations.
  EXPECT_GT(make_sequence_preset("corridor-loop-rig3", o).world.quads.size(),
            make_sequence_preset("room-mono", o).world.quads.size());
  EXPECT_DOUBLE_EQ(make_sequence_preset("corridor-loop-rig3").options.seconds, 60.0);
  EXPECT_DOUBLE_EQ(make_sequence_preset("room-mono").options.seconds, 30.0);
  // Low-texture walls.
  const SequenceSpec low = make_sequence_preset("room-rig3-lowtexture", o);
  for (const TexturedQuad& q : low.world.quads) EXPECT_EQ(q.low_texture, q.kind == QuadKind::kWall);
}

TEST(SequencePresets, FrameTimesAreExactEpochNanoseconds) {
  SequenceOptions o;
  o.seconds = 1.0;
  o.camera_rate_hz = 30.0;
  const std::vector<int64_t> t = make_sequence_preset("room-mono", o).frame_times_ns();
  ASSERT_EQ(t.size(), 31u);
  EXPECT_EQ(t[0], kSimEpochNs);
  EXPECT_EQ(t[1] - t[0], 33333333);
  EXPECT_EQ(t[2] - t[0], 66666667);
  EXPECT_EQ(t[30] - t[0], 1000000000);
}

TEST(SequencePresets, Session2SharesTheWorldButNotTrajectoryOrLight) {
  SequenceOptions o;
  o.seconds = 5.0;
  const SequenceSpec s1 = make_sequence_preset("room-rig3-fisheye", o);
  o.session2 = true;
  const SequenceSpec s2 = make_sequence_preset("room-rig3-fisheye", o);
  ASSERT_EQ(s1.world.quads.size(), s2.world.quads.size());
  for (std::size_t i = 0; i < s1.world.quads.size(); ++i) {
    EXPECT_EQ(s1.world.quads[i].origin, s2.world.quads[i].origin);
    EXPECT_EQ(s1.world.quads[i].texture_seed, s2.world.quads[i].texture_seed);
  }
  EXPECT_EQ(s2.trajectory->start_ns(), s1.trajectory->start_ns() + kSession2OffsetNs);
  const SE3 a = s1.trajectory->at(s1.trajectory->start_ns() + 4000000000).T_w_b;
  const SE3 b = s2.trajectory->at(s2.trajectory->start_ns() + 4000000000).T_w_b;
  EXPECT_GT((a.translation() - b.translation()).norm(), 0.05);
  EXPECT_NE(s2.imu.seed, s1.imu.seed);
  EXPECT_LT(s2.degradations.base_lighting.gain, 0.9);
  EXPECT_DOUBLE_EQ(s1.degradations.base_lighting.gain, 1.0);
  // A different seed is a different world.
  o.seed = 2;
  o.session2 = false;
  const SequenceSpec other = make_sequence_preset("room-rig3-fisheye", o);
  EXPECT_NE(other.world.quads.front().texture_seed, s1.world.quads.front().texture_seed);
}

TEST(SequencePresets, LightingPresetChangesTheCameraResponse) {
  SequenceOptions o;
  o.seconds = 10.0;
  const SequenceSpec spec = make_sequence_preset("room-rig3-lighting", o);
  const int64_t t0 = spec.trajectory->start_ns();
  auto gain = [&](int cam, double s) { return spec.degradations.lighting(cam, t0 + static_cast<int64_t>(s * 1e9)).gain; };
  EXPECT_NEAR(gain(1, 1.0), 1.0, 0.05);
  EXPECT_NEAR(gain(1, 5.0), 0.45, 0.05);   // dimmed
  EXPECT_NEAR(gain(1, 5.6), 1.0, 0.05);    // back at once
  EXPECT_NEAR(gain(2, 7.0), 1.6, 0.1);     // over-exposed camera
  EXPECT_NEAR(gain(0, 7.0), 1.15, 0.06);
  EXPECT_NEAR(spec.degradations.lighting(0, t0 + 9000000000).gamma, 1.5, 1e-9);
}

TEST(ScaleRig, KeepsTheFieldOfViewAndPixelCentres) {
  const SequenceSpec spec = make_sequence_preset("room-rig3-fisheye");
  const Rig half = scale_rig(spec.rig, 0.5);
  ASSERT_EQ(half.size(), 3u);
  EXPECT_EQ(half.model(0).width(), 320);
  EXPECT_EQ(half.model(0).height(), 240);
  EXPECT_NEAR(half.model(0).max_half_fov(), spec.rig.model(0).max_half_fov(), 1e-12);
  // The same ray hits the corresponding pixel: (u + 0.5) * s - 0.5.
  const Eigen::Vector3d p(0.3, -0.2, 1.0);
  Eigen::Vector2d full_uv, half_uv;
  ASSERT_TRUE(spec.rig.model(0).project(p, &full_uv));
  ASSERT_TRUE(half.model(0).project(p, &half_uv));
  EXPECT_NEAR(half_uv.x(), (full_uv.x() + 0.5) * 0.5 - 0.5, 1e-9);
  EXPECT_NEAR(half_uv.y(), (full_uv.y() + 0.5) * 0.5 - 0.5, 1e-9);
  EXPECT_EQ(half.T_b_c(1).matrix(), spec.rig.T_b_c(1).matrix());
  EXPECT_THROW(scale_rig(spec.rig, 0.0), Error);
}

TEST(Preview, ContactSheetHasOneTilePerCameraAndFrame) {
  std::vector<ContactSheetRow> rows(2);
  rows[0].label = "cam0";
  rows[1].label = "depth0";
  for (int i = 0; i < 3; ++i) {
    rows[0].tiles.push_back(cv::Mat(480, 640, CV_8UC1, cv::Scalar(100 + 20 * i)));
    rows[1].tiles.push_back(cv::Mat(480, 640, CV_32F, cv::Scalar(1.0 + i)));
  }
  const cv::Mat sheet = make_contact_sheet(rows, {"a", "b", "c"}, 160);
  EXPECT_EQ(sheet.type(), CV_8UC1);
  EXPECT_EQ(sheet.cols, 3 * 160);
  EXPECT_EQ(sheet.rows, 2 * 120);
  // Tile contents (away from the label and border): gray levels and depth shading.
  EXPECT_EQ(sheet.at<uint8_t>(100, 80), 100);
  EXPECT_EQ(sheet.at<uint8_t>(100, 2 * 160 + 80), 140);
  EXPECT_GT(sheet.at<uint8_t>(120 + 100, 80), sheet.at<uint8_t>(120 + 100, 2 * 160 + 80));  // near = bright
  EXPECT_THROW(make_contact_sheet({}, {}), Error);
  const cv::Mat d = depth_to_gray((cv::Mat_<float>(1, 3) << 0.0f, 0.3f, 8.0f));
  EXPECT_EQ(d.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(d.at<uint8_t>(0, 1), 255);
  EXPECT_EQ(d.at<uint8_t>(0, 2), 40);
}

// The real-sensor presets: their own camera rates (unless asked otherwise), readout times that
// do not depend on the image scale, Kinect depth timing, and the KITTI-like rig.
TEST(SequencePresets, RealSensorPresetsTimingDepthAndRig) {
  SequenceOptions o;
  o.seconds = 3.0;
  o.image_scale = 0.5;
  const SequenceSpec kinect = make_sequence_preset("room-rgbd-kinect", o);
  EXPECT_EQ(kinect.camera_rate_hz, 30.0);
  EXPECT_EQ(kinect.frame_times_ns().size(), 91u);
  EXPECT_NEAR(kinect.exposure.line_delay_s * kinect.rig.model(0).height(), 0.030, 1e-12);
  EXPECT_TRUE(kinect.exposure.active());
  EXPECT_EQ(kinect.depth_cameras, std::vector<int>{0});
  EXPECT_EQ(kinect.depth_time_offset_ns, 8000000);
  EXPECT_DOUBLE_EQ(kinect.depth_drop_probability, 0.02);
  EXPECT_DOUBLE_EQ(kinect.depth_noise.sigma_quadratic, 1.425e-3);
  EXPECT_GT(kinect.depth_noise.dark_albedo_level, 0.0);
  EXPECT_TRUE(kinect.write_tum_layout);

  const SequenceSpec rolling = make_sequence_preset("room-stereo-rolling-shutter", o);
  EXPECT_EQ(rolling.camera_rate_hz, 20.0);
  EXPECT_NEAR(rolling.exposure.line_delay_s * rolling.rig.model(0).height(), 0.020, 1e-12);
  EXPECT_EQ(rolling.rig.size(), 2u);

  const SequenceSpec street = make_sequence_preset("street-stereo-10hz", o);
  EXPECT_EQ(street.camera_rate_hz, 10.0);
  EXPECT_EQ(street.frame_times_ns().size(), 31u);
  EXPECT_FALSE(street.exposure.active());  // global shutter
  ASSERT_EQ(street.rig.size(), 2u);
  EXPECT_EQ(street.rig.model(0).width(), 621);
  EXPECT_EQ(street.rig.model(0).height(), 188);
  EXPECT_NEAR((street.rig.T_b_c(0).translation() - street.rig.T_b_c(1).translation()).norm(), 0.54, 1e-12);
  EXPECT_NEAR(street.textures.texels_per_metre, 40.0, 1e-12);
  // An explicit rate wins over the preset's; a negative one is an error.
  o.camera_rate_hz = 15.0;
  EXPECT_EQ(make_sequence_preset("street-stereo-10hz", o).camera_rate_hz, 15.0);
  EXPECT_EQ(make_sequence_preset("room-mono", o).camera_rate_hz, 15.0);
  o.camera_rate_hz = -1.0;
  EXPECT_THROW(make_sequence_preset("street-stereo-10hz", o), Error);
}

}  // namespace
}  // namespace geoflow
