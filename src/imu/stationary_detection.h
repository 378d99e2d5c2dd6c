// Detects that the body rests at the start of an IMU recording and estimates from that period
// the gyroscope bias and the gravity direction (roll and pitch of the body).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "imu/imu_types.h"

namespace geoflow {

struct StationaryDetectionOptions {
  double min_duration_s = 0.5;        // shortest rest that counts
  double max_accel_norm_std = 0.1;    // m/s^2, std of |accel| over the window
  double max_gyro_std = 0.02;         // rad/s, norm of the per-axis std of the gyro
  double max_gyro_mean = 0.1;         // rad/s, |mean gyro| (at rest the gyro reads its bias)
  double max_gravity_error = 0.5;     // m/s^2, | |mean accel| - gravity_magnitude |
  double gravity_magnitude = kGravityMagnitude;
  double extension_step_s = 0.05;     // how the rest period is grown past min_duration_s
};

struct StationaryEstimate {
  bool stationary = false;
  std::string reason;                  // why not, when not stationary
  int64_t t_start_ns = 0, t_end_ns = 0;  // the rest period used (first and last sample)
  int num_samples = 0;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();   // mean gyro over the rest
  Eigen::Vector3d gravity_b = -Eigen::Vector3d::UnitZ(); // unit gravity direction, body frame
  // Body attitude with zero yaw: R_w_b * gravity_b = (0, 0, -1). R_w_b = Ry(pitch) Rx(roll)
  // in the Z-Y-X (yaw-pitch-roll) convention.
  Eigen::Matrix3d R_w_b = Eigen::Matrix3d::Identity();
  double roll = 0.0, pitch = 0.0;      // rad
  double accel_norm_mean = 0.0, accel_norm_std = 0.0, gyro_std = 0.0;
};

// Tests the whole window against the thresholds (requires >= 2 samples spanning
// min_duration_s) and, when it is at rest, estimates bias and attitude from all of it.
StationaryEstimate check_stationary(const ImuSamples& window,
                                    const StationaryDetectionOptions& options = {});

// The longest rest at the start of `samples`: the first min_duration_s must be at rest; the
// period then grows in extension_step_s steps while the trailing min_duration_s window stays
// at rest. Estimates use the whole period found.
StationaryEstimate detect_stationary_start(const ImuSamples& samples,
                                           const StationaryDetectionOptions& options = {});

}  // namespace geoflow
