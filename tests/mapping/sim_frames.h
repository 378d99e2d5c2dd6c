// Test helpers for the mapping tests: turns a feature-level simulator scenario into tracked
// Frames (one per simulated keyframe) as the tracker would hand them over.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "geometry/so3.h"
#include "map/frame.h"
#include "map/map.h"
#include "sim/feature_sim.h"

namespace geoflow {
namespace test {

// Track ids: unique over cameras, one track per landmark and camera.
inline int64_t track_id(int camera, int landmark) {
  return static_cast<int64_t>(camera) * 10'000'000 + landmark;
}

// One random 256-bit descriptor per landmark; each observation flips `flip_bits` random bits.
struct SyntheticDescriptors {
  std::vector<cv::Mat> landmark;
  int flip_bits = 6;
  uint64_t seed = 0;
  SyntheticDescriptors(std::size_t count, uint64_t s) : seed(s) {
    std::mt19937_64 rng(s);
    std::uniform_int_distribution<int> byte(0, 255);
    for (std::size_t i = 0; i < count; ++i) {
      cv::Mat d(1, 32, CV_8U);
      for (int b = 0; b < 32; ++b) d.at<uint8_t>(0, b) = static_cast<uint8_t>(byte(rng));
      landmark.push_back(d);
    }
  }
  cv::Mat observe(int landmark_index, uint64_t draw) const {
    std::mt19937_64 rng(seed ^ (draw * 0x9E3779B97F4A7C15ull));
    std::uniform_int_distribution<int> bit(0, 255);
    cv::Mat d = landmark[static_cast<std::size_t>(landmark_index)].clone();
    for (int i = 0; i < flip_bits; ++i) {
      const int b = bit(rng);
      d.at<uint8_t>(0, b / 8) ^= static_cast<uint8_t>(1u << (b % 8));
    }
    return d;
  }
};

struct FrameOptions {
  bool with_descriptors = true;
  bool with_imu = true;
  // Tracker-like pose error added to the ground truth (metres, radians), seeded.
  double position_noise = 0.0;
  double rotation_noise = 0.0;
  uint64_t seed = 1;
  int imu_from = -1;  // simulated keyframe the pre-integration starts at (-1: the previous one)
};

// The frame of simulated keyframe k: every observation of that keyframe as a keypoint with its
// track id, no map point yet, the true pose (plus noise) and the pre-integration from keyframe
// k - 1 (none for k == 0).
inline Frame make_frame(const FeatureScenario& s, int k, const SyntheticDescriptors* descriptors,
                        const FrameOptions& options) {
  Frame f;
  f.index = static_cast<std::size_t>(k);
  f.t_ns = s.keyframes[static_cast<std::size_t>(k)].t_ns;
  f.T_w_b = s.keyframes[static_cast<std::size_t>(k)].T_w_b;
  f.v_w = s.keyframes[static_cast<std::size_t>(k)].v_w;
  if (options.position_noise > 0.0 || options.rotation_noise > 0.0) {
    std::mt19937_64 rng(options.seed * 7919 + static_cast<uint64_t>(k));
    std::normal_distribution<double> n(0.0, 1.0);
    Vector6d d;
    d << options.position_noise * n(rng), options.position_noise * n(rng),
        options.position_noise * n(rng), options.rotation_noise * n(rng),
        options.rotation_noise * n(rng), options.rotation_noise * n(rng);
    f.T_w_b = SE3(f.T_w_b.quaternion() * so3_exp_quat(d.tail<3>()),
                  f.T_w_b.translation() + d.head<3>());
  }
  f.cameras.resize(s.rig.size());
  for (std::size_t c = 0; c < s.rig.size(); ++c) {
    f.cameras[c].image = cv::Mat();
  }
  std::vector<std::vector<cv::Mat>> rows(s.rig.size());
  for (std::size_t i = 0; i < s.observations.size(); ++i) {
    const FeatureObservation& o = s.observations[i];
    if (o.keyframe != k) continue;
    FrameCamera& cam = f.cameras[static_cast<std::size_t>(o.camera)];
    Keypoint kp;
    kp.uv = o.uv.cast<float>();
    kp.octave = o.octave;
    kp.scale = std::pow(1.2f, static_cast<float>(o.octave));
    cam.keypoints.push_back(kp);
    cam.track_ids.push_back(track_id(o.camera, o.landmark));
    cam.point_ids.push_back(kNoMapPoint);
    cam.inlier.push_back(true);
    cam.depth.push_back(0.0f);
    if (descriptors != nullptr && options.with_descriptors) {
      rows[static_cast<std::size_t>(o.camera)].push_back(descriptors->observe(o.landmark, i));
    }
  }
  for (std::size_t c = 0; c < s.rig.size(); ++c) {
    if (!rows[c].empty()) cv::vconcat(rows[c], f.cameras[c].descriptors);
  }
  const int from = options.imu_from >= 0 ? options.imu_from : k - 1;
  if (options.with_imu && k > 0 && from < k) {
    PreintegratedImu pre(ImuBias(), s.noise);
    pre.add_samples(s.imu.samples, s.keyframes[static_cast<std::size_t>(from)].t_ns, f.t_ns);
    f.imu_from_keyframe = pre;
  }
  return f;
}

// The simulated IMU samples in (t0, t1].
inline ImuSamples imu_between(const FeatureScenario& s, int64_t t0, int64_t t1) {
  ImuSamples out;
  for (const ImuSample& x : s.imu.samples) {
    if (x.t_ns > t0 && x.t_ns <= t1) out.push_back(x);
  }
  return out;
}

// Landmark index of a map point: the landmark of the track of its first observation.
inline int landmark_of(const Map& map, const MapPoint& p) {
  const PointObservation& o = p.observations.front();
  const KeyFrame& kf = *map.keyframe(o.keyframe);
  const int64_t tid = kf.cameras[static_cast<std::size_t>(o.camera)].track_ids[static_cast<std::size_t>(o.keypoint)];
  return static_cast<int>(tid % 10'000'000);
}

// Attaches to the frame's keypoints the map points their tracks have in the map's keyframes
// (what the tracker's stage 1 does for tracked map points).
inline void attach_known_points(const Map& map, Frame* f) {
  std::map<int64_t, MapPointId> by_track;
  for (KeyFrameId id : map.keyframe_ids()) {
    const KeyFrame& kf = *map.keyframe(id);
    for (const KeyFrameCamera& cam : kf.cameras) {
      for (std::size_t i = 0; i < cam.size(); ++i) {
        if (cam.point_ids[i] != kNoMapPoint && cam.track_ids[i] >= 0) by_track[cam.track_ids[i]] = cam.point_ids[i];
      }
    }
  }
  for (FrameCamera& cam : f->cameras) {
    for (std::size_t i = 0; i < cam.size(); ++i) {
      auto it = by_track.find(cam.track_ids[i]);
      if (it != by_track.end()) cam.point_ids[i] = it->second;
    }
  }
}

}  // namespace test
}  // namespace geoflow
