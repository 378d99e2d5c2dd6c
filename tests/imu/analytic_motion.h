// A smooth body motion with closed-form pose, velocity, acceleration, body rate and specific
// force, and IMU sampling of it (exact or noisy, seeded); ground truth for the imu tests.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "geometry/se3.h"
#include "imu/imu_types.h"

namespace geoflow::test {

// offset + amplitude * sin(omega t + phase) and its first two derivatives.
struct Sinusoid {
  double offset = 0.0, amplitude = 0.0, omega = 0.0, phase = 0.0;
  double value(double t) const { return offset + amplitude * std::sin(omega * t + phase); }
  double d1(double t) const { return amplitude * omega * std::cos(omega * t + phase); }
  double d2(double t) const { return -amplitude * omega * omega * std::sin(omega * t + phase); }
};

struct MotionState {
  SE3 T_w_b;
  Eigen::Vector3d v_w, a_w, omega_b, specific_force_b;
};

inline Eigen::Vector3d gravity_w() { return Eigen::Vector3d(0.0, 0.0, -kGravityMagnitude); }

// Rotation R = Rz(yaw) Ry(pitch) Rx(roll) with sinusoidal Euler angles, sinusoidal position per
// axis. Optionally the body rests until `stationary_until_s` and then starts moving through a
// C1 time warp tau(t) (tau' ramps 0 -> 1 over `ramp_s` by smoothstep), so the motion and the
// IMU signals stay smooth (set stationary_start).
class AnalyticMotion {
 public:
  Sinusoid yaw, pitch, roll;
  Sinusoid px, py, pz;
  bool stationary_start = false;
  double stationary_until_s = 0.0;
  double ramp_s = 1.0;

  MotionState at(double t) const {
    double tau, tau_d, tau_dd;
    warp(t, &tau, &tau_d, &tau_dd);
    const double y = yaw.value(tau), p = pitch.value(tau), r = roll.value(tau);
    const Eigen::Matrix3d Rz = Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Matrix3d Rx = Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d R = Rz * Ry * Rx;
    // Body rate of Rz Ry Rx: each Euler rate rotated back into the body frame.
    const Eigen::Vector3d omega_tau =
        Rx.transpose() * Ry.transpose() * Eigen::Vector3d(0, 0, yaw.d1(tau)) +
        Rx.transpose() * Eigen::Vector3d(0, pitch.d1(tau), 0) +
        Eigen::Vector3d(roll.d1(tau), 0, 0);
    const Eigen::Vector3d pos(px.value(tau), py.value(tau), pz.value(tau));
    const Eigen::Vector3d dpos(px.d1(tau), py.d1(tau), pz.d1(tau));
    const Eigen::Vector3d ddpos(px.d2(tau), py.d2(tau), pz.d2(tau));
    MotionState s;
    s.T_w_b = SE3(R, pos);
    s.omega_b = omega_tau * tau_d;
    s.v_w = dpos * tau_d;
    s.a_w = ddpos * tau_d * tau_d + dpos * tau_dd;
    s.specific_force_b = R.transpose() * (s.a_w - gravity_w());
    return s;
  }

 private:
  void warp(double t, double* tau, double* tau_d, double* tau_dd) const {
    const double t0 = stationary_until_s;
    if (!stationary_start) {
      *tau = t, *tau_d = 1.0, *tau_dd = 0.0;
    } else if (t <= t0) {
      *tau = 0.0, *tau_d = 0.0, *tau_dd = 0.0;
    } else if (t < t0 + ramp_s) {
      const double u = (t - t0) / ramp_s;
      *tau = ramp_s * (u * u * u - 0.5 * u * u * u * u);
      *tau_d = 3.0 * u * u - 2.0 * u * u * u;
      *tau_dd = (6.0 * u - 6.0 * u * u) / ramp_s;
    } else {
      *tau = 0.5 * ramp_s + (t - t0 - ramp_s);
      *tau_d = 1.0, *tau_dd = 0.0;
    }
  }
};

// A handheld-like motion: ~0.5-1 rad/s rotation, ~0.5 m position swings, 1-3 m/s^2.
inline AnalyticMotion make_handheld_motion() {
  AnalyticMotion m;
  m.yaw = {0.3, 0.6, 1.3, 0.2};
  m.pitch = {0.1, 0.25, 1.9, 0.7};
  m.roll = {-0.05, 0.3, 2.3, 1.1};
  m.px = {1.0, 0.6, 1.7, 0.0};
  m.py = {-0.5, 0.45, 2.1, 0.9};
  m.pz = {1.2, 0.25, 2.9, 0.3};
  return m;
}

inline int64_t seconds_to_ns(double t) { return static_cast<int64_t>(std::llround(t * 1e9)); }
inline double ns_to_seconds(int64_t t_ns) { return 1e-9 * static_cast<double>(t_ns); }

// Exact IMU samples at t0_ns + k * period over [t0_ns, t1_ns] (inclusive where on the grid).
inline ImuSamples sample_imu(const AnalyticMotion& motion, int64_t t0_ns, int64_t t1_ns,
                             int64_t period_ns, const Eigen::Vector3d& b_g = Eigen::Vector3d::Zero(),
                             const Eigen::Vector3d& b_a = Eigen::Vector3d::Zero()) {
  ImuSamples out;
  for (int64_t t = t0_ns; t <= t1_ns; t += period_ns) {
    const MotionState s = motion.at(ns_to_seconds(t));
    out.push_back({t, s.omega_b + b_g, s.specific_force_b + b_a});
  }
  return out;
}

// Noisy IMU: discrete white noise (density / sqrt(period)) and a bias random walk
// (random_walk * sqrt(period) per sample) starting at b_g0, b_a0. The true biases per sample are
// returned alongside.
struct NoisyImu {
  ImuSamples samples;
  std::vector<Eigen::Vector3d> b_g, b_a;
};

inline NoisyImu sample_noisy_imu(const AnalyticMotion& motion, int64_t t0_ns, int64_t t1_ns,
                                 int64_t period_ns, const ImuNoise& noise,
                                 const Eigen::Vector3d& b_g0, const Eigen::Vector3d& b_a0,
                                 uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto gauss3 = [&]() { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  const double dt = ns_to_seconds(period_ns);
  NoisyImu out;
  Eigen::Vector3d b_g = b_g0, b_a = b_a0;
  for (int64_t t = t0_ns; t <= t1_ns; t += period_ns) {
    const MotionState s = motion.at(ns_to_seconds(t));
    ImuSample sample;
    sample.t_ns = t;
    sample.gyro = s.omega_b + b_g + noise.gyroscope_noise_density / std::sqrt(dt) * gauss3();
    sample.accel =
        s.specific_force_b + b_a + noise.accelerometer_noise_density / std::sqrt(dt) * gauss3();
    out.samples.push_back(sample);
    out.b_g.push_back(b_g);
    out.b_a.push_back(b_a);
    b_g += noise.gyroscope_random_walk * std::sqrt(dt) * gauss3();
    b_a += noise.accelerometer_random_walk * std::sqrt(dt) * gauss3();
  }
  return out;
}

// Ground-truth pre-integrated deltas between two times (body frame of the first).
struct TrueDeltas {
  Eigen::Matrix3d dR;
  Eigen::Vector3d dv, dp;
};

inline TrueDeltas true_deltas(const AnalyticMotion& motion, double t_i, double t_j) {
  const MotionState a = motion.at(t_i), b = motion.at(t_j);
  const double dt = t_j - t_i;
  const Eigen::Matrix3d Ri = a.T_w_b.rotation();
  TrueDeltas d;
  d.dR = Ri.transpose() * b.T_w_b.rotation();
  d.dv = Ri.transpose() * (b.v_w - a.v_w - gravity_w() * dt);
  d.dp = Ri.transpose() * (b.T_w_b.translation() - a.T_w_b.translation() - a.v_w * dt -
                           0.5 * gravity_w() * dt * dt);
  return d;
}

}  // namespace geoflow::test
