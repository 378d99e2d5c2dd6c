// Test helper: a synthetic multi-camera visual-inertial BA problem built from the simulator's
// room world, trajectory, rig presets and IMU simulator: ground truth, noisy pixel
// observations with known outliers, pre-integrated IMU between keyframes, perturbed initial
// values.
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
#include "sim/imu_simulator.h"
#include "sim/rig_presets.h"
#include "sim/trajectory.h"
#include "sim/world.h"

namespace geoflow::test {

struct BaScenarioOptions {
  uint64_t seed = 1;
  int num_keyframes = 12;
  double keyframe_interval_s = 0.3;
  double first_keyframe_s = 3.0;  // after the handheld trajectory's static start and blend
  int num_landmarks = 450;
  double pixel_sigma0 = 1.0;      // noise at octave 0 (matches BaOptions::sigma0_px)
  double scale_factor = 1.2;
  int max_octave = 2;
  double outlier_fraction = 0.0;
  bool with_imu = true;
  double gyro_bias_norm = 0.02;   // rad/s
  double accel_bias_norm = 0.1;   // m/s^2
  bool depth_on_camera0 = false;  // RGB-D depth for camera 0's observations
  double depth_sigma = 0.01;      // m (matches depth_sigma_const with quadratic 0)
  // Initial values: pose perturbation of exactly these magnitudes in random directions.
  double pose_error_m = 0.10;
  double pose_error_rad = 5.0 * M_PI / 180.0;
  double point_error_m = 0.05;    // Gaussian per axis
  double velocity_error = 0.1;    // m/s Gaussian per axis
  int num_fixed_keyframes = 2;    // the oldest ones keep ground truth and `fixed`
  bool imu_edges_to_fixed = false;
};

struct BaScenario {
  std::unique_ptr<Rig> rig;
  BaProblem problem;                 // initial values, fixed flags
  std::vector<BaKeyframe> truth;     // ground-truth keyframe states (with true biases)
  std::vector<Eigen::Vector3d> true_points;
  std::vector<bool> true_outlier;    // per observation
};

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

inline BaScenario make_ba_scenario(const BaScenarioOptions& o) {
  BaScenario sc;
  sc.rig = std::make_unique<Rig>(make_rig3_fisheye());
  const Rig& rig = *sc.rig;
  sc.problem.rig = sc.rig.get();
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);

  const World world = make_room_world(o.seed);
  const double seconds = o.first_keyframe_s + o.keyframe_interval_s * o.num_keyframes + 1.0;
  const auto traj = make_room_trajectory(MotionStyle::kHandheld, seconds, o.seed);

  ImuNoise noise;
  ImuSimOptions imu_options;
  imu_options.random_initial_bias = false;
  imu_options.initial_b_g = o.gyro_bias_norm * random_unit(rng);
  imu_options.initial_b_a = o.accel_bias_norm * random_unit(rng);
  imu_options.seed = o.seed + 100;
  const SimulatedImu imu = simulate_imu(*traj, noise, imu_options);

  auto bias_at = [&](int64_t t_ns) {
    std::size_t best = 0;
    for (std::size_t i = 0; i < imu.samples.size(); ++i) {
      if (std::llabs(imu.samples[i].t_ns - t_ns) < std::llabs(imu.samples[best].t_ns - t_ns)) best = i;
    }
    ImuBias b;
    b.b_g = imu.b_g[best];
    b.b_a = imu.b_a[best];
    return b;
  };

  for (int k = 0; k < o.num_keyframes; ++k) {
    const int64_t t = traj->start_ns() +
                      static_cast<int64_t>(1e9 * (o.first_keyframe_s + k * o.keyframe_interval_s));
    const BodyState s = traj->at(t);
    BaKeyframe f;
    f.t_ns = t;
    f.T_w_b = s.T_w_b;
    f.v_w = s.v_w;
    f.bias = bias_at(t);
    sc.truth.push_back(f);
  }

  sc.true_points = sample_surface_points(world, o.num_landmarks, o.seed + 7);
  for (const Eigen::Vector3d& P : sc.true_points) {
    BaPoint bp;
    bp.P_w = P + o.point_error_m * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    sc.problem.points.push_back(bp);
  }

  // Observations: in the image, in front, not occluded by another quad.
  for (int k = 0; k < o.num_keyframes; ++k) {
    const SE3& T_w_b = sc.truth[k].T_w_b;
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const SE3 T_w_c = T_w_b * rig.T_b_c(c);
      const CameraModel& model = rig.model(c);
      for (std::size_t i = 0; i < sc.true_points.size(); ++i) {
        const Eigen::Vector3d& P = sc.true_points[i];
        Eigen::Vector2d uv;
        if (!rig.project(c, T_w_b, P, &uv) || !model.in_image(uv, 2.0)) continue;
        const Eigen::Vector3d ray = P - T_w_c.translation();
        const double dist = ray.norm();
        if (dist < 0.3) continue;
        RayHit hit;
        if (world.intersect(T_w_c.translation(), ray / dist, &hit, dist + 1.0) &&
            hit.distance < dist - 0.02) {
          continue;
        }
        BaObservation ob;
        ob.keyframe = k;
        ob.camera = static_cast<int>(c);
        ob.point = static_cast<int>(i);
        ob.octave = static_cast<int>(u01(rng) * (o.max_octave + 1)) % (o.max_octave + 1);
        const double sigma = o.pixel_sigma0 * std::pow(o.scale_factor, ob.octave);
        ob.uv = uv + sigma * Eigen::Vector2d(n01(rng), n01(rng));
        bool outlier = false;
        if (u01(rng) < o.outlier_fraction) {
          // A wrong match: anywhere in the image at least 30 px from the true projection.
          for (;;) {
            const Eigen::Vector2d w(u01(rng) * (model.width() - 1), u01(rng) * (model.height() - 1));
            if ((w - uv).norm() > 30.0) {
              ob.uv = w;
              break;
            }
          }
          outlier = true;
        }
        if (o.depth_on_camera0 && c == 0) {
          const Eigen::Vector3d p_c = T_w_c.inverse() * P;
          ob.depth = p_c.z() + (outlier ? 0.0 : o.depth_sigma * n01(rng));
        }
        sc.problem.observations.push_back(ob);
        sc.true_outlier.push_back(outlier);
      }
    }
  }

  for (int k = 0; k < o.num_keyframes; ++k) {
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
    for (int k = 0; k + 1 < o.num_keyframes; ++k) {
      if (!o.imu_edges_to_fixed && k < o.num_fixed_keyframes) continue;
      BaImuEdge e;
      e.from = k;
      e.to = k + 1;
      e.preintegration = PreintegratedImu(sc.problem.keyframes[k].bias, noise);
      e.preintegration.add_samples(imu.samples, sc.truth[k].t_ns, sc.truth[k + 1].t_ns);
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
inline PoseErrors pose_errors(const std::vector<BaKeyframe>& est, const std::vector<BaKeyframe>& truth,
                              std::size_t first = 0) {
  PoseErrors e;
  double sp = 0.0, sr = 0.0;
  std::size_t n = 0;
  for (std::size_t k = first; k < est.size(); ++k, ++n) {
    sp += (est[k].T_w_b.translation() - truth[k].T_w_b.translation()).squaredNorm();
    const double ang = so3_log(Eigen::Matrix3d(truth[k].T_w_b.rotation().transpose() *
                                               est[k].T_w_b.rotation()))
                           .norm();
    sr += ang * ang;
  }
  if (n == 0) return e;
  e.position_rmse_m = std::sqrt(sp / n);
  e.rotation_rmse_deg = std::sqrt(sr / n) * 180.0 / M_PI;
  return e;
}

}  // namespace geoflow::test
