#include "sim/sequence_presets.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "sim/rig_presets.h"
#include "sim/sim_random.h"

namespace geoflow {
namespace {

enum class Scene { kRoom, kCorridor, kStreet };

struct PresetInfo {
  std::string description;
  Scene scene = Scene::kRoom;
  double default_seconds = 30.0;
  std::function<Rig()> rig;
  double rate_hz = 20.0;  // camera rate unless SequenceOptions sets one
};

// A TUM-like RGB-D camera (640x480, fx = fy = 525, no distortion) looking forward.
Rig make_rgbd_rig() {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 640, 480, {525.0, 525.0, 319.5, 239.5}, {}),
                  SE3(camera_mount_rotation(0.0, 0.0), Eigen::Vector3d(0.05, 0.02, 0.0))});
  return rig;
}

// The corridor sequence runs a lap in 8/9 of its time and then revisits the start for the rest:
// loop detection needs several keyframes at the old places (a view in the corridor shares few
// features with one 1 m away), which the lap's end alone, overlapping its start for a fraction
// of a second, does not give.
double corridor_lap_seconds(double seconds) { return seconds * 8.0 / 9.0; }

const std::map<std::string, PresetInfo>& presets() {
  static const std::map<std::string, PresetInfo> table = {
      {"room-mono", {"room, one EuRoC-like 752x480 pinhole camera", Scene::kRoom, 30.0, make_mono_pinhole_rig}},
      {"room-stereo", {"room, EuRoC-like 752x480 stereo pair (11 cm)", Scene::kRoom, 30.0, make_stereo_pinhole_rig}},
      {"room-rig3-fisheye",
       {"room, three 190 deg Kannala-Brandt fisheyes (front, left, right), 640x480", Scene::kRoom, 30.0,
        make_rig3_fisheye}},
      {"room-rig3-pinhole",
       {"room, three 110 deg 752x480 pinholes (front, left, right) overlapping at their image edges", Scene::kRoom,
        30.0, make_rig3_pinhole}},
      {"rig5-pinhole",
       {"room, Hilti-like rig of five 720x540 pinholes (front stereo, left, right, up)", Scene::kRoom, 30.0,
        make_rig5_pinhole}},
      {"corridor-loop-rig3",
       {"a lap of a 30 x 12 m corridor ring and on past the start for an eighth of the time (the revisit that closes "
        "the loop), three fisheyes",
        Scene::kCorridor, 60.0, make_rig3_fisheye}},
      {"room-rgbd",
       {"room, 640x480 pinhole with noisy depth (EuRoC cam0 + depth0, and TUM RGB-D files)", Scene::kRoom, 30.0,
        make_rgbd_rig}},
      {"room-rig3-blackout",
       {"room-rig3-fisheye with cam1 black for 10 s in the middle (a third of a shorter sequence)", Scene::kRoom,
        30.0, make_rig3_fisheye}},
      {"room-rig3-lighting",
       {"room-rig3-fisheye with illumination ramps and sudden changes per camera", Scene::kRoom, 30.0,
        make_rig3_fisheye}},
      {"room-rig3-occlusion",
       {"room-rig3-fisheye with cam0 half covered by a near object for a third of the sequence", Scene::kRoom, 30.0,
        make_rig3_fisheye}},
      {"room-rig3-lowtexture",
       {"room-rig3-fisheye with nearly textureless walls (floor, ceiling and boxes textured)", Scene::kRoom, 30.0,
        make_rig3_fisheye}},
      {"room-rgbd-kinect",
       {"room-rgbd as a Kinect v1 sees it, 30 Hz: TUM fr1/rpy-like fast turns (~100 deg/s peak) near one spot, "
        "rolling shutter (30 ms readout), 10 ms motion blur, auto-exposure steps (+/-15-30 % every 2 s) and drift, "
        "depth with sigma = 1.425e-3 z^2, 1/8 px disparity steps, holes at discontinuities and on dark surfaces, "
        "0.5-4.5 m, 8 ms late, 2 % of depth frames dropped",
        Scene::kRoom, 30.0, make_rgbd_rig, 30.0}},
      {"room-stereo-rolling-shutter",
       {"room-stereo with rolling shutters (20 ms readout), 8 ms motion blur and auto-exposure steps (+/-15-30 % "
        "every 2 s) and drift",
        Scene::kRoom, 30.0, make_stereo_pinhole_rig}},
      {"street-stereo-10hz",
       {"driving (KITTI-like), 10 Hz: 1241x376 stereo with a 0.54 m baseline at 10-13 m/s along a winding street "
        "(bends of up to ~2.5 deg per frame) between building facades, auto-exposure steps and drift; textures at "
        "a tenth of --texels-per-metre",
        Scene::kStreet, 30.0, make_kitti_stereo_rig, 10.0}},
  };
  return table;
}

std::string valid_names() {
  std::string s;
  for (const auto& [name, info] : presets()) s += (s.empty() ? "" : ", ") + name;
  return s;
}

int64_t seconds_to_ns(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

// Lighting changes of room-rig3-lighting, as fractions of the sequence.
void add_lighting_events(DegradationSchedule* d, int64_t start, double seconds) {
  auto at = [&](double f) { return start + seconds_to_ns(f * seconds); };
  // Everything slowly dims to 45 % (clouds, dimmer), then the light comes back at once.
  IlluminationChange dim;
  dim.camera = -1;
  dim.start_ns = at(0.2);
  dim.ramp_end_ns = at(0.4);
  dim.until_ns = at(0.55);
  dim.gain = 0.45;
  d->illumination_changes.push_back(dim);
  // cam2 is suddenly over-exposed for a while (facing a window).
  IlluminationChange flash;
  flash.camera = 2;
  flash.start_ns = flash.ramp_end_ns = at(0.65);
  flash.until_ns = at(0.8);
  flash.gain = 1.6;
  flash.offset = 25.0;
  d->illumination_changes.push_back(flash);
  // cam0's response curve changes (auto-exposure/gamma switch) and stays.
  IlluminationChange gamma;
  gamma.camera = 0;
  gamma.start_ns = at(0.5);
  gamma.ramp_end_ns = at(0.6);
  gamma.gamma = 1.5;
  gamma.gain = 1.15;
  d->illumination_changes.push_back(gamma);
}

// Rolling shutter, blur, auto-exposure and Kinect depth of the real-sensor presets. The readout
// time is per image, so the line delay follows the (scaled) row count.
void add_real_sensor_effects(const std::string& name, int64_t start, double seconds, SequenceSpec* spec) {
  const int rows = spec->rig.model(0).height();
  DegradationSchedule& d = spec->degradations;
  d.drift_amplitude = 0.1;
  d.drift_period_s = 7.0;
  add_auto_exposure_steps(&d, start, start + seconds_to_ns(seconds), 2.0, 0.3, derive_seed(spec->seed, 23));
  if (name == "room-rgbd-kinect") {
    spec->exposure.line_delay_s = 0.030 / rows;
    spec->exposure.exposure_s = 0.010;
    spec->exposure.blur_samples = 5;
    spec->depth_cameras = {0};
    spec->add_depth_noise = true;
    spec->depth_noise = kinect_v1_depth_noise();
    spec->depth_time_offset_ns = 8'000'000;
    spec->depth_drop_probability = 0.02;
    spec->write_tum_layout = true;
  } else if (name == "room-stereo-rolling-shutter") {
    spec->exposure.line_delay_s = 0.020 / rows;
    spec->exposure.exposure_s = 0.008;
    spec->exposure.blur_samples = 5;
  }
  // street-stereo-10hz: global shutters with short daylight exposures (KITTI's cameras), AE only.
}

}  // namespace

std::vector<int64_t> SequenceSpec::frame_times_ns() const {
  std::vector<int64_t> times;
  if (!trajectory || !(camera_rate_hz > 0.0)) return times;
  const double period_ns = 1e9 / camera_rate_hz;
  for (int64_t k = 0;; ++k) {
    const int64_t t = trajectory->start_ns() + static_cast<int64_t>(std::llround(k * period_ns));
    if (t > trajectory->end_ns()) break;
    times.push_back(t);
  }
  return times;
}

std::vector<std::string> sequence_preset_names() {
  std::vector<std::string> names;
  for (const auto& [name, info] : presets()) names.push_back(name);
  return names;
}

std::string sequence_preset_description(const std::string& name) {
  const auto it = presets().find(name);
  if (it == presets().end()) throw Error("unknown preset '" + name + "'; valid presets: " + valid_names());
  return it->second.description + " (default " + std::to_string(static_cast<int>(it->second.default_seconds)) +
         " s at " + std::to_string(static_cast<int>(it->second.rate_hz)) + " Hz)";
}

Rig scale_rig(const Rig& rig, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) throw Error("scale_rig: the scale must be positive");
  if (scale == 1.0) return rig;
  Rig out;
  for (const RigCamera& cam : rig.cameras()) {
    const CameraModel& m = *cam.model;
    const int w = std::max(8, static_cast<int>(std::lround(m.width() * scale)));
    const int h = std::max(8, static_cast<int>(std::lround(m.height() * scale)));
    const double sx = static_cast<double>(w) / m.width(), sy = static_cast<double>(h) / m.height();
    std::vector<double> intr = m.intrinsics();
    intr[0] *= sx;
    intr[1] *= sy;
    intr[2] = (intr[2] + 0.5) * sx - 0.5;
    intr[3] = (intr[3] + 0.5) * sy - 0.5;
    // A fisheye keeps its image circle; a pinhole's limit follows its (scaled) image border.
    const double fov = m.type_name() == "kannala-brandt" ? m.max_half_fov() : 0.0;
    RigCamera scaled = cam;
    scaled.model = make_camera_model(m.type_name(), w, h, intr, m.distortion(), fov);
    out.add_camera(scaled);
  }
  return out;
}

SequenceSpec make_sequence_preset(const std::string& name, const SequenceOptions& options) {
  const auto it = presets().find(name);
  if (it == presets().end()) throw Error("unknown preset '" + name + "'; valid presets: " + valid_names());
  if (!(options.camera_rate_hz >= 0.0) || !std::isfinite(options.camera_rate_hz) || !(options.imu_rate_hz > 0.0)) {
    throw Error("simulate: the camera rate must be positive (or 0 for the preset's) and the IMU rate positive");
  }
  if (!(options.image_scale > 0.0) || !(options.texels_per_metre > 0.0)) {
    throw Error("simulate: image scale and texel density must be positive");
  }
  const PresetInfo& info = it->second;
  SequenceSpec spec;
  spec.preset = name;
  spec.description = info.description;
  spec.options = options;
  spec.seed = options.seed;
  const double seconds = options.seconds > 0.0 ? options.seconds : info.default_seconds;
  spec.options.seconds = seconds;
  spec.camera_rate_hz = options.camera_rate_hz > 0.0 ? options.camera_rate_hz : info.rate_hz;
  spec.options.camera_rate_hz = spec.camera_rate_hz;

  // The world depends on the seed only: session 2 revisits the same place.
  const double street_speed = 10.0;
  switch (info.scene) {
    case Scene::kRoom: spec.world = make_room_world(options.seed); break;
    case Scene::kCorridor: spec.world = make_corridor_loop_world(options.seed); break;
    // The trajectory covers at most 1.2 * speed * seconds of road; 80 m more stay in view ahead.
    case Scene::kStreet: spec.world = make_street_world(options.seed, 1.2 * street_speed * seconds + 80.0); break;
  }
  if (name == "room-rig3-lowtexture") make_walls_low_texture(&spec.world);

  const int64_t start = kSimEpochNs + (options.session2 ? kSession2OffsetNs : 0);
  const uint64_t trajectory_seed = derive_seed(options.seed, options.session2 ? 2 : 1);
  if (name == "room-rgbd-kinect") {
    spec.trajectory = make_room_rpy_trajectory(seconds, trajectory_seed, start);
  } else if (info.scene == Scene::kRoom) {
    spec.trajectory = make_room_trajectory(MotionStyle::kHandheld, seconds, trajectory_seed, start);
  } else if (info.scene == Scene::kCorridor) {
    spec.trajectory = make_corridor_loop_trajectory(MotionStyle::kHandheld, seconds, trajectory_seed, start,
                                                    corridor_lap_seconds(seconds));
  } else {
    spec.trajectory = make_street_trajectory(seconds, trajectory_seed, start, street_speed);
  }

  spec.rig = scale_rig(info.rig(), options.image_scale);
  spec.imu.rate_hz = options.imu_rate_hz;
  spec.imu.seed = derive_seed(options.seed, options.session2 ? 12 : 11);
  spec.imu_noise.rate_hz = options.imu_rate_hz;

  // Street surfaces are seen from ~5-50 m: a tenth of the room density matches the pixels there.
  spec.textures.texels_per_metre = options.texels_per_metre * (info.scene == Scene::kStreet ? 0.1 : 1.0);
  spec.textures.image_folder = options.texture_folder;

  DegradationSchedule& d = spec.degradations;
  d.seed = derive_seed(options.seed, options.session2 ? 22 : 21);
  if (options.session2) {
    // Another time of day: darker, flatter response, a little haze.
    d.base_lighting.gain = 0.72;
    d.base_lighting.gamma = 1.2;
    d.base_lighting.offset = 6.0;
  }
  const int64_t mid = start + seconds_to_ns(0.5 * seconds);
  if (name == "room-rig3-blackout") {
    const int64_t half = seconds_to_ns(0.5 * std::min(10.0, seconds / 3.0));
    d.outages.push_back({1, mid - half, mid + half, OutageKind::kBlack});
  } else if (name == "room-rig3-occlusion") {
    const int64_t half = seconds_to_ns(seconds / 6.0);
    d.outages.push_back({0, mid - half, mid + half, OutageKind::kOccluded});
  } else if (name == "room-rig3-lighting") {
    add_lighting_events(&d, start, seconds);
  } else if (name == "room-rgbd") {
    spec.depth_cameras = {0};
    spec.add_depth_noise = true;
    spec.write_tum_layout = true;
  } else if (name == "room-rgbd-kinect" || name == "room-stereo-rolling-shutter" || name == "street-stereo-10hz") {
    add_real_sensor_effects(name, start, seconds, &spec);
  }
  return spec;
}

}  // namespace geoflow
