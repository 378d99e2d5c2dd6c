// Pose prediction for the next frame without (or before) a usable IMU state: the constant
// velocity model on SE(3), optionally with the rotation replaced by the integrated gyroscope.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "geometry/se3.h"
#include "imu/imu_types.h"
#include "imu/preintegration.h"

namespace geoflow {

// T_w_b at t_now when the body keeps the motion it had from t_before to t_last:
// T_last * exp(log(T_before^-1 T_last) * (t_now - t_last) / (t_last - t_before)).
// Returns T_last when t_last <= t_before.
SE3 constant_velocity_prediction(const SE3& T_w_b_before, int64_t t_before_ns,
                                 const SE3& T_w_b_last, int64_t t_last_ns, int64_t t_now_ns);

// World velocity of that motion, (p_last - p_before) / dt; zero when t_last <= t_before.
Eigen::Vector3d constant_velocity_estimate(const SE3& T_w_b_before, int64_t t_before_ns,
                                           const SE3& T_w_b_last, int64_t t_last_ns);

// Body rotation from t_start to t_end integrated from the gyroscope with bias b_g
// (R_start_end, i.e. R_w_end = R_w_start * result). Throws Error when the samples do not cover
// the interval (see imu_measurements_between).
Eigen::Matrix3d gyro_rotation(const ImuSamples& samples, int64_t t_start_ns, int64_t t_end_ns,
                              const Eigen::Vector3d& b_g);

}  // namespace geoflow
