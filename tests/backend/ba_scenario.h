// Test helper: a multi-camera visual-inertial BA problem from the feature-level simulator (room
// world, handheld trajectory, 3-fisheye rig, IMU): ground truth, noisy observations with known
// outliers, pre-integrated IMU between keyframes, perturbed initial values.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "backend/ba_types.h"
#include "geometry/so3.h"
#include "imu/preintegration.h"
#include "sim/feature_sim.h"
#include "sim/rig_presets.h"

namespace geoflow::test {

struct BaScenarioOptions {
  uint64_t seed = 1;
  int num_keyframes = 13;
  double keyframe_interval_s = 0.3;
  double first_keyframe_s = 3.0;  // after the handheld trajectory's static start and blend
  int num_landmarks = 450;
  double pixel_sigma0 = 1.0;  // noise at octave 0 (matches BaOptions::sigma0_px)
  double scale_factor = 1.2;
  int max_octave = 2;  // octaves 0..max_octave
  double outlier_fraction = 0.0;
  bool with_imu = true;
  double gyro_bias_norm = 0.02;   // rad/s
  double accel_bias_norm = 0.1;   // m/s^2
  bool depth_on_camera0 = false;  // RGB-D depth for camera 0's observations
  double depth_sigma = 0.01;      // m (matches depth_sigma_const with quadratic 0)
  // Initial values: pose perturbation of exactly these magnitudes in random directions.
  double pose_error_m = 0.10;
  double pose_error_rad = 5.0 * M_PI / 180.0;
  double point_error_m = 0.05;  // Gaussian per axis
  double velocity_error = 0.1;  // m/s Gaussian per axis
  int num_fixed_keyframes = 3;  // the oldest ones keep ground truth and `fixed` (older
                                // covisible keyframes of a local BA)
  bool imu_edges_to_fixed = false;
};

struct BaScenario {
  std::unique_ptr<FeatureScenario> feature;  // the simulator's scenario (owns the rig)
  BaProblem problem;                         // initial values, fixed flags
  std::vector<BaKeyframe> truth;             // ground-truth keyframe states (with true biases)
  std::vector<Eigen::Vector3d> true_points;
  std::vector<bool> true_outlier;  // per observation
};

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

inline BaScenario make_ba_scenario(const BaScenarioOptions& o) {
  FeatureScenarioOptions fo;
  fo.world = SimWorldKind::kRoom;
  fo.rig = make_rig3_fisheye();
  fo.motion = MotionStyle::kHandheld;
  fo.seconds = o.first_keyframe_s + o.keyframe_interval_s * o.num_keyframes + 1.0;
  fo.keyframe_rate_hz = 1.0 / o.keyframe_interval_s;
  fo.num_landmarks = o.num_landmarks;
  fo.observation.pixel_noise_sigma = o.pixel_sigma0;
  fo.observation.octave_scale = o.scale_factor;
  fo.observation.num_octaves = o.max_octave + 1;
  fo.observation.outlier_fraction = o.outlier_fraction;
  fo.imu.random_initial_bias = false;
  std::mt19937_64 rng(o.seed);
  fo.imu.initial_b_g = o.gyro_bias_norm * random_unit(rng);
  fo.imu.initial_b_a = o.accel_bias_norm * random_unit(rng);
  fo.seed = o.seed;

  BaScenario sc;
  sc.feature = std::make_unique<FeatureScenario>(make_feature_scenario(fo));
  const FeatureScenario& fs = *sc.feature;
  sc.problem.rig = &fs.rig;
  std::normal_distribution<double> n01(0.0, 1.0);

  // Keyframes from first_keyframe_s on (after the handheld start's rest and blend).
  const int64_t t_first =
      fs.trajectory->start_ns() + static_cast<int64_t>(1e9 * o.first_keyframe_s);
  std::vector<int> kf_index(fs.keyframes.size(), -1);
  for (std::size_t i = 0; i < fs.keyframes.size(); ++i) {
    if (fs.keyframes[i].t_ns + 1000 < t_first ||
        static_cast<int>(sc.truth.size()) >= o.num_keyframes)
      continue;
    kf_index[i] = static_cast<int>(sc.truth.size());
    BaKeyframe f;
    f.t_ns = fs.keyframes[i].t_ns;
    f.T_w_b = fs.keyframes[i].T_w_b;
    f.v_w = fs.keyframes[i].v_w;
    f.bias.b_g = fs.keyframe_b_g[i];
    f.bias.b_a = fs.keyframe_b_a[i];
    sc.truth.push_back(f);
  }

  sc.true_points = fs.landmarks_w;
  for (const Eigen::Vector3d& P : sc.true_points) {
    BaPoint bp;
    bp.P_w = P + o.point_error_m * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    sc.problem.points.push_back(bp);
  }
  for (const FeatureObservation& fob : fs.observations) {
    const int k = kf_index[fob.keyframe];
    if (k < 0) continue;
    BaObservation ob;
    ob.keyframe = k;
    ob.camera = fob.camera;
    ob.point = fob.landmark;
    ob.uv = fob.uv;
    ob.octave = fob.octave;
    if (o.depth_on_camera0 && ob.camera == 0) {
      const Eigen::Vector3d p_c =
          (sc.truth[k].T_w_b * fs.rig.T_b_c(0)).inverse() * sc.true_points[ob.point];
      ob.depth = p_c.z() + (fob.is_outlier ? 0.0 : o.depth_sigma * n01(rng));
    }
    sc.problem.observations.push_back(ob);
    sc.true_outlier.push_back(fob.is_outlier);
  }

  for (int k = 0; k < static_cast<int>(sc.truth.size()); ++k) {
    BaKeyframe f = sc.truth[k];
    if (k < o.num_fixed_keyframes) {
      f.fixed = true;
    } else {
      f.T_w_b = SE3(f.T_w_b.rotation() * so3_exp(o.pose_error_rad * random_unit(rng)),
                    f.T_w_b.translation() + o.pose_error_m * random_unit(rng));
      f.v_w += o.velocity_error * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      f.bias = ImuBias();
    }
    sc.problem.keyframes.push_back(f);
  }
  if (o.with_imu) {
    for (int k = 0; k + 1 < static_cast<int>(sc.truth.size()); ++k) {
      if (!o.imu_edges_to_fixed && k < o.num_fixed_keyframes) continue;
      BaImuEdge e;
      e.from = k;
      e.to = k + 1;
      e.preintegration = PreintegratedImu(sc.problem.keyframes[k].bias, fs.noise);
      e.preintegration.add_samples(fs.imu.samples, sc.truth[k].t_ns, sc.truth[k + 1].t_ns);
      sc.problem.imu_edges.push_back(std::move(e));
    }
  }
  return sc;
}

struct PoseErrors {
  double position_rmse_m = 0.0;
  double rotation_rmse_deg = 0.0;
};

// Errors over keyframes [first, end) against ground truth (no alignment: the gauge is fixed).
inline PoseErrors pose_errors(const std::vector<BaKeyframe>& est,
                              const std::vector<BaKeyframe>& truth, std::size_t first = 0) {
  PoseErrors e;
  double sp = 0.0, sr = 0.0;
  std::size_t n = 0;
  for (std::size_t k = first; k < est.size(); ++k, ++n) {
    sp += (est[k].T_w_b.translation() - truth[k].T_w_b.translation()).squaredNorm();
    const double ang =
        so3_log(Eigen::Matrix3d(truth[k].T_w_b.rotation().transpose() * est[k].T_w_b.rotation()))
            .norm();
    sr += ang * ang;
  }
  if (n == 0) return e;
  e.position_rmse_m = std::sqrt(sp / n);
  e.rotation_rmse_deg = std::sqrt(sr / n) * 180.0 / M_PI;
  return e;
}

}  // namespace geoflow::test
