// Named simulated sequences (world + rig + trajectory + IMU + degradations + output layout),
// the recipes behind `geoflow simulate --preset NAME`.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "imu/imu_types.h"
#include "sim/degradation.h"
#include "sim/depth_noise.h"
#include "sim/exposure.h"
#include "sim/imu_simulator.h"
#include "sim/render.h"
#include "sim/texture.h"
#include "sim/trajectory.h"
#include "sim/world.h"

namespace geoflow {

// Timestamps of session 1 start here (EuRoC V1_01's first image), so ns precision matters
// everywhere. Session 2 starts one hour later.
constexpr int64_t kSimEpochNs = 1403715273262142976;
constexpr int64_t kSession2OffsetNs = 3600LL * 1000000000LL;

struct SequenceOptions {
  double seconds = 0.0;          // <= 0: the preset's default
  uint64_t seed = 1;             // world, textures, trajectory, IMU noise, sensor noise
  double camera_rate_hz = 0.0;   // 0: the preset's rate (20 Hz unless the preset says otherwise)
  double imu_rate_hz = 200.0;
  // Same world (same seed), another trajectory and another light: a second mapping session.
  bool session2 = false;
  // Scales every camera's resolution and intrinsics (e.g. 0.25 for fast tests).
  double image_scale = 1.0;
  std::string texture_folder;    // optional images for the textures (see TextureOptions)
  double texels_per_metre = 400.0;
};

struct SequenceSpec {
  std::string preset;
  std::string description;
  SequenceOptions options;
  World world;
  Rig rig;
  std::shared_ptr<const SimTrajectory> trajectory;
  ImuNoise imu_noise;
  ImuSimOptions imu;
  double camera_rate_hz = 20.0;
  // Cameras that also get a depth image: mav0/depthK in the EuRoC layout. Depth is z along the
  // optical axis for pinhole cameras and range along the ray for fisheyes.
  std::vector<int> depth_cameras;
  bool add_depth_noise = false;
  DepthNoiseOptions depth_noise;
  // Depth frames are rendered at the image stamp + depth_time_offset_ns (an unsynchronised depth
  // sensor, global shutter) but stamped like the image; a fraction depth_drop_probability of the
  // depth frames (seeded) are all holes (a dropped depth frame). With add_depth_noise, dark
  // surfaces get holes from the rendered albedo (see DepthNoiseOptions::dark_albedo_level).
  int64_t depth_time_offset_ns = 0;
  double depth_drop_probability = 0.0;
  // Rolling shutter and motion blur of every camera's image (inactive: an instantaneous
  // global-shutter render at the stamp, as before).
  ExposureTiming exposure;
  // Also write the TUM RGB-D layout (camera 0 and its depth) into the same folder. The EuRoC
  // layout is primary (it carries the full IMU and every camera); the TUM files are hard links
  // to the same PNGs plus rgb.txt, depth.txt, groundtruth.txt (body poses) and accelerometer.txt.
  bool write_tum_layout = false;
  DegradationSchedule degradations;
  TextureOptions textures;
  RenderOptions render;
  uint64_t seed = 1;
  // Camera timestamps: start + k / camera_rate_hz (integer ns) while <= the trajectory's end.
  std::vector<int64_t> frame_times_ns() const;
};

// room-mono, room-stereo, room-rig3-fisheye, room-rig3-pinhole, rig5-pinhole, corridor-loop-rig3, room-rgbd,
// room-rig3-blackout, room-rig3-lighting, room-rig3-occlusion, room-rig3-lowtexture, and the
// real-sensor ones: room-rgbd-kinect, room-stereo-rolling-shutter, street-stereo-10hz.
std::vector<std::string> sequence_preset_names();
// One line per preset for --list.
std::string sequence_preset_description(const std::string& name);

// Builds a preset. Throws geoflow::Error listing the valid names for an unknown one, and for
// non-positive rates or scales.
SequenceSpec make_sequence_preset(const std::string& name, const SequenceOptions& options = SequenceOptions());

// The rig with every camera's image size and intrinsics scaled (pixel-centre convention kept:
// c' = (c + 0.5) * s - 0.5); extrinsics and distortion unchanged.
Rig scale_rig(const Rig& rig, double scale);

}  // namespace geoflow
