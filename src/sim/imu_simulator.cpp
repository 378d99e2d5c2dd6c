#include "sim/imu_simulator.h"

#include <cmath>
#include <random>
#include <string>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {
namespace {

Eigen::Vector3d gaussian3(std::mt19937_64& rng) {
  const double x = gaussian(rng), y = gaussian(rng), z = gaussian(rng);
  return Eigen::Vector3d(x, y, z);
}

// A random direction scaled to `norm`.
Eigen::Vector3d random_vector_with_norm(std::mt19937_64& rng, double norm) {
  if (norm == 0.0) return Eigen::Vector3d::Zero();
  Eigen::Vector3d d = gaussian3(rng);
  while (d.norm() < 1e-6) d = gaussian3(rng);
  return norm * d.normalized();
}

void check_non_negative(double value, const char* name) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw Error(std::string("simulate_imu: ") + name + " must be finite and >= 0, got " +
                std::to_string(value));
  }
}

}  // namespace

ImuSimOptions ImuSimOptions::noise_free(double rate_hz) {
  ImuSimOptions o;
  o.rate_hz = rate_hz;
  o.add_white_noise = false;
  o.add_bias_random_walk = false;
  o.random_initial_bias = false;
  return o;
}

ImuSample ideal_imu_sample(const BodyState& state, const Eigen::Vector3d& b_g,
                           const Eigen::Vector3d& b_a) {
  const Eigen::Vector3d g_w(0.0, 0.0, -kGravityMagnitude);
  ImuSample s;
  s.t_ns = state.t_ns;
  s.gyro = state.omega_b + b_g;
  s.accel = state.T_w_b.quaternion().conjugate() * (state.a_w - g_w) + b_a;
  return s;
}

SimulatedImu simulate_imu(const SimTrajectory& trajectory, const ImuNoise& noise,
                          const ImuSimOptions& options) {
  if (!(options.rate_hz > 0.0) || !std::isfinite(options.rate_hz) || options.rate_hz > 1e6) {
    throw Error("simulate_imu: rate_hz must be in (0, 1e6], got " +
                std::to_string(options.rate_hz));
  }
  check_non_negative(noise.gyroscope_noise_density, "gyroscope_noise_density");
  check_non_negative(noise.gyroscope_random_walk, "gyroscope_random_walk");
  check_non_negative(noise.accelerometer_noise_density, "accelerometer_noise_density");
  check_non_negative(noise.accelerometer_random_walk, "accelerometer_random_walk");
  check_non_negative(options.initial_gyro_bias_norm, "initial_gyro_bias_norm");
  check_non_negative(options.initial_accel_bias_norm, "initial_accel_bias_norm");
  if (!options.initial_b_g.allFinite() || !options.initial_b_a.allFinite()) {
    throw Error("simulate_imu: initial biases must be finite");
  }

  const int64_t start = trajectory.start_ns(), end = trajectory.end_ns();
  const double period_ns = 1e9 / options.rate_hz;
  const double dt = 1.0 / options.rate_hz;
  // Discrete-time equivalents of the continuous densities.
  const double sigma_g = noise.gyroscope_noise_density * std::sqrt(options.rate_hz);
  const double sigma_a = noise.accelerometer_noise_density * std::sqrt(options.rate_hz);
  const double sigma_bg = noise.gyroscope_random_walk * std::sqrt(dt);
  const double sigma_ba = noise.accelerometer_random_walk * std::sqrt(dt);

  // Separate streams so e.g. turning the random walk off leaves the white noise unchanged.
  std::mt19937_64 bias_rng(derive_seed(options.seed, 1));
  std::mt19937_64 white_rng(derive_seed(options.seed, 2));
  std::mt19937_64 walk_rng(derive_seed(options.seed, 3));

  Eigen::Vector3d b_g = options.initial_b_g, b_a = options.initial_b_a;
  if (options.random_initial_bias) {
    b_g = random_vector_with_norm(bias_rng, options.initial_gyro_bias_norm);
    b_a = random_vector_with_norm(bias_rng, options.initial_accel_bias_norm);
  }

  SimulatedImu out;
  const int64_t count = static_cast<int64_t>(std::floor((end - start) / period_ns + 1e-9)) + 1;
  out.samples.reserve(count);
  out.b_g.reserve(count);
  out.b_a.reserve(count);
  for (int64_t k = 0; k < count; ++k) {
    const int64_t t = start + static_cast<int64_t>(std::llround(k * period_ns));
    if (t > end) break;
    ImuSample sample = ideal_imu_sample(trajectory.at(t), b_g, b_a);
    if (options.add_white_noise) {
      sample.gyro += sigma_g * gaussian3(white_rng);
      sample.accel += sigma_a * gaussian3(white_rng);
    }
    out.samples.push_back(sample);
    out.b_g.push_back(b_g);
    out.b_a.push_back(b_a);
    if (options.add_bias_random_walk) {
      b_g += sigma_bg * gaussian3(walk_rng);
      b_a += sigma_ba * gaussian3(walk_rng);
    }
  }
  return out;
}

SimulatedImu simulate_imu(const SimTrajectory& trajectory, const ImuNoise& noise, double rate_hz,
                          bool add_noise, uint64_t seed) {
  ImuSimOptions options = add_noise ? ImuSimOptions() : ImuSimOptions::noise_free(rate_hz);
  options.rate_hz = rate_hz;
  options.seed = seed;
  return simulate_imu(trajectory, noise, options);
}

}  // namespace geoflow
