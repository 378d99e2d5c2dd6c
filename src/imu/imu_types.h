// Raw IMU samples and the IMU noise model (Kalibr imu.yaml names and units).
// Shared by the readers, the simulator, pre-integration and the back-end.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace geoflow {

struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // rad/s, body frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // m/s^2 specific force, body frame
};

using ImuSamples = std::vector<ImuSample>;

// Continuous-time densities as Kalibr and EuRoC write them. Defaults: EuRoC's ADIS16448.
struct ImuNoise {
  double gyroscope_noise_density = 1.6968e-04;      // rad/s/sqrt(Hz)
  double gyroscope_random_walk = 1.9393e-05;        // rad/s^2/sqrt(Hz)
  double accelerometer_noise_density = 2.0000e-3;   // m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 3.0000e-3;     // m/s^3/sqrt(Hz)
  double rate_hz = 200.0;
};

constexpr double kGravityMagnitude = 9.81;  // m/s^2, along -z of the world frame

}  // namespace geoflow
