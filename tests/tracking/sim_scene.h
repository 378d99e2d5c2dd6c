// Rendered simulator frames for the tracking tests: a preset's world, rig, trajectory and IMU,
// rendered on demand (and cached) as MultiFrames, plus ground-truth helpers (ray casting).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "imu/preintegration.h"
#include "io/dataset_reader.h"
#include "sim/imu_simulator.h"
#include "sim/render.h"
#include "sim/sequence_presets.h"
#include "sim/texture.h"

namespace geoflow::test {

class SimScene {
 public:
  // seconds of trajectory at camera_rate_hz; image_scale shrinks the rig for speed.
  SimScene(const std::string& preset, double seconds, double image_scale, double texels_per_metre,
           double camera_rate_hz = 20.0, uint64_t seed = 1)
      : spec_(make_preset(preset, seconds, image_scale, texels_per_metre, camera_rate_hz, seed)),
        textures_(spec_.world, spec_.textures) {
    RenderOptions ro = spec_.render;
    ro.threads = 1;
    renderer_ = std::make_unique<RigRenderer>(spec_.world, textures_, spec_.rig, ro);
    ImuSimOptions io = ImuSimOptions::noise_free(spec_.imu.rate_hz);
    imu_ = simulate_imu(*spec_.trajectory, spec_.imu_noise, io);
    noisy_imu_ = simulate_imu(*spec_.trajectory, spec_.imu_noise, spec_.imu);  // noise and biases
    times_ = spec_.frame_times_ns();
  }

  const Rig& rig() const { return spec_.rig; }
  const World& world() const { return spec_.world; }
  const SimTrajectory& trajectory() const { return *spec_.trajectory; }
  const ImuNoise& imu_noise() const { return spec_.imu_noise; }
  std::size_t num_frames() const { return times_.size(); }
  // First frame after the handheld static start and blend (full walking motion).
  std::size_t first_moving_frame() const {
    std::size_t i = 0;
    while (i + 1 < times_.size() && times_[i] < times_.front() + 3'000'000'000LL) ++i;
    return i;
  }
  int64_t time(std::size_t i) const { return times_.at(i); }
  SE3 pose(std::size_t i) const { return spec_.trajectory->at(times_.at(i)).T_w_b; }
  Eigen::Vector3d velocity(std::size_t i) const { return spec_.trajectory->at(times_.at(i)).v_w; }
  // True biases of the noisy IMU at (or just before) frame i.
  ImuBias noisy_bias(std::size_t i) const {
    std::size_t j = 0;
    while (j + 1 < noisy_imu_.samples.size() && noisy_imu_.samples[j + 1].t_ns <= time(i)) ++j;
    ImuBias b;
    b.b_g = noisy_imu_.b_g.at(j);
    b.b_a = noisy_imu_.b_a.at(j);
    return b;
  }

  // Camera k of frame i (cached), optionally black.
  const cv::Mat& image(std::size_t i, std::size_t k) const {
    auto key = std::make_pair(i, k);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    RenderedView v = renderer_->render(k, pose(i), CameraLighting(), 1000 * i + k);
    return cache_.emplace(key, v.image).first->second;
  }

  // Frame i with the IMU samples in (t_{i-1}, t_i] (all up to t_0 for the first): exact ones,
  // or with white noise and bias random walk from random initial biases.
  MultiFrame frame(std::size_t i, const std::vector<std::size_t>& black_cameras = {},
                   bool noisy_imu = false) const {
    MultiFrame f;
    f.index = i;
    f.t_ns = time(i);
    for (std::size_t k = 0; k < rig().size(); ++k) {
      f.camera_t_ns.push_back(f.t_ns);
      bool black = false;
      for (std::size_t b : black_cameras) black = black || b == k;
      const CameraModel& m = rig().model(k);
      f.images.push_back(black ? cv::Mat(cv::Mat::zeros(m.height(), m.width(), CV_8UC1))
                               : image(i, k).clone());
    }
    const int64_t t_prev = i == 0 ? std::numeric_limits<int64_t>::min() : time(i - 1);
    for (const ImuSample& s : (noisy_imu ? noisy_imu_ : imu_).samples) {
      if (s.t_ns > t_prev && s.t_ns <= f.t_ns) f.imu.push_back(s);
    }
    return f;
  }

  // World point seen at pixel uv of camera k at frame i (ray cast), false when none.
  bool surface_point(std::size_t i, std::size_t k, const Eigen::Vector2d& uv,
                     Eigen::Vector3d* P_w) const {
    Eigen::Vector3d f_b;
    if (!rig().bearing_in_body(k, uv, &f_b)) return false;
    const SE3 T_w_b = pose(i);
    const Eigen::Vector3d origin = T_w_b * rig().T_b_c(k).translation();
    RayHit hit;
    if (!world().intersect(origin, T_w_b.rotation() * f_b, &hit)) return false;
    *P_w = hit.point_w;
    return true;
  }

  // Whether P_w is seen (not occluded) from camera k at frame i.
  bool visible(std::size_t i, std::size_t k, const Eigen::Vector3d& P_w) const {
    const SE3 T_w_b = pose(i);
    const Eigen::Vector3d origin = T_w_b * rig().T_b_c(k).translation();
    const Eigen::Vector3d d = P_w - origin;
    RayHit hit;
    if (!world().intersect(origin, d, &hit, d.norm() + 1.0)) return true;
    return hit.distance > d.norm() - 1e-3;  // metres along the ray
  }

 private:
  static SequenceSpec make_preset(const std::string& preset, double seconds, double scale,
                                  double texels, double rate, uint64_t seed) {
    SequenceOptions o;
    o.seconds = seconds;
    o.image_scale = scale;
    o.texels_per_metre = texels;
    o.camera_rate_hz = rate;
    o.seed = seed;
    return make_sequence_preset(preset, o);
  }

  SequenceSpec spec_;
  SceneTextures textures_;
  std::unique_ptr<RigRenderer> renderer_;
  SimulatedImu imu_, noisy_imu_;
  std::vector<int64_t> times_;
  mutable std::map<std::pair<std::size_t, std::size_t>, cv::Mat> cache_;
};

// The 3-fisheye room scene (5 s, full 640x480 images) shared by the tests of this binary.
inline const SimScene& shared_fisheye_scene() {
  static const SimScene* scene = new SimScene("room-rig3-fisheye", 5.0, 1.0, 200.0);
  return *scene;
}

}  // namespace geoflow::test
