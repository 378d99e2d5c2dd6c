// IMU-rate propagation of a body state (pose and world velocity) through IMU samples with a
// given bias: the tracker's pose prediction for the next frame.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "imu/imu_interpolation.h"
#include "imu/imu_types.h"
#include "imu/preintegration.h"

namespace geoflow {

struct StampedNavState {
  int64_t t_ns = 0;
  NavState state;
};

// One step of length dt (s, > 0) with the measurement already averaged over it, integrated
// exactly for a constant bias-corrected (gyro, accel) like PreintegratedImu does, plus gravity.
NavState propagate_imu_step(const NavState& state, double dt, const Eigen::Vector3d& gyro,
                            const Eigen::Vector3d& accel, const ImuBias& bias,
                            const Eigen::Vector3d& g_w);

// The state at t_target_ns, starting from `start` at t_start_ns, with midpoint steps over the
// samples and linear interpolation at both ends (exactly the steps of
// PreintegratedImu::add_samples, so the result equals its predict()). t_target_ns == t_start_ns
// returns `start`; t_target_ns < t_start_ns throws geoflow::Error, as do samples that do not
// cover the interval within max_extrapolation_ns.
NavState propagate_imu(const NavState& start, int64_t t_start_ns, const ImuBias& bias,
                       const ImuSamples& samples, int64_t t_target_ns, const Eigen::Vector3d& g_w,
                       int64_t max_extrapolation_ns = kDefaultMaxImuExtrapolationNs);

// The same propagation, returning the state at every measurement point: t_start_ns, each
// sample strictly inside the interval, and t_target_ns.
std::vector<StampedNavState> propagate_imu_states(
    const NavState& start, int64_t t_start_ns, const ImuBias& bias, const ImuSamples& samples,
    int64_t t_target_ns, const Eigen::Vector3d& g_w,
    int64_t max_extrapolation_ns = kDefaultMaxImuExtrapolationNs);

}  // namespace geoflow
