// IMU measurements from an analytic trajectory: exact specific force and angular rate plus
// white noise and bias random walk following the Kalibr/EuRoC continuous-time noise model.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "imu/imu_types.h"
#include "sim/trajectory.h"

namespace geoflow {

struct SimulatedImu {
  ImuSamples samples;
  std::vector<Eigen::Vector3d> b_g, b_a;  // true biases at each sample (same length as samples)
};

struct ImuSimOptions {
  double rate_hz = 200.0;
  // White measurement noise (sigma_d = density * sqrt(rate)) and bias random walk
  // (sigma = random_walk * sqrt(dt) per step), both from the ImuNoise densities.
  bool add_white_noise = true;
  bool add_bias_random_walk = true;
  // Initial biases: drawn from the seed with the given norms (random directions) when
  // random_initial_bias, otherwise initial_b_g / initial_b_a as given.
  bool random_initial_bias = true;
  double initial_gyro_bias_norm = 0.01;    // rad/s
  double initial_accel_bias_norm = 0.05;   // m/s^2
  Eigen::Vector3d initial_b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_b_a = Eigen::Vector3d::Zero();
  uint64_t seed = 0;

  // No noise, no random walk, zero biases: the exact measurements.
  static ImuSimOptions noise_free(double rate_hz = 200.0);
};

// Samples at t = start + k * (1e9 / rate_hz) ns (rounded) for every such t <= end_ns:
//   gyro  = omega_b + b_g + n_g
//   accel = R_w_b^T (a_w - g_w) + b_a + n_a,   g_w = (0, 0, -kGravityMagnitude).
// Throws geoflow::Error for rate_hz <= 0 or negative noise densities.
SimulatedImu simulate_imu(const SimTrajectory& trajectory, const ImuNoise& noise,
                          const ImuSimOptions& options);

// add_noise = false: exact values with zero biases; true: random initial biases, white noise
// and bias random walk with ImuSimOptions' default magnitudes.
SimulatedImu simulate_imu(const SimTrajectory& trajectory, const ImuNoise& noise, double rate_hz,
                          bool add_noise, uint64_t seed);

// The noise-free measurement of one body state with given biases (used by tests and by callers
// that need a single exact sample).
ImuSample ideal_imu_sample(const BodyState& state, const Eigen::Vector3d& b_g = Eigen::Vector3d::Zero(),
                           const Eigen::Vector3d& b_a = Eigen::Vector3d::Zero());

}  // namespace geoflow
