#include "imu/imu_propagation.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/rotation_integrals.h"

namespace geoflow {

NavState propagate_imu_step(const NavState& state, double dt, const Eigen::Vector3d& gyro,
                            const Eigen::Vector3d& accel, const ImuBias& bias,
                            const Eigen::Vector3d& g_w) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw Error("propagate_imu_step: step length must be finite and > 0, got " +
                std::to_string(dt) + " s");
  }
  const Eigen::Vector3d phi = (gyro - bias.b_g) * dt;
  const Eigen::Vector3d a = accel - bias.b_a;
  const Eigen::Matrix3d R = state.T_w_b.rotation();
  const Eigen::Vector3d& p = state.T_w_b.translation();
  NavState out;
  out.v_w = state.v_w + R * (so3_left_jacobian(phi) * a) * dt + g_w * dt;
  out.T_w_b = SE3(state.T_w_b.quaternion() * so3_exp_quat(phi),
                  p + state.v_w * dt + R * (so3_double_integral(phi) * a) * dt * dt +
                      0.5 * g_w * dt * dt);
  return out;
}

std::vector<StampedNavState> propagate_imu_states(const NavState& start, int64_t t_start_ns,
                                                  const ImuBias& bias, const ImuSamples& samples,
                                                  int64_t t_target_ns, const Eigen::Vector3d& g_w,
                                                  int64_t max_extrapolation_ns) {
  if (t_target_ns < t_start_ns) {
    throw Error("propagate_imu: target time " + std::to_string(t_target_ns) +
                " ns is before the start time " + std::to_string(t_start_ns) + " ns");
  }
  std::vector<StampedNavState> out{{t_start_ns, start}};
  if (t_target_ns == t_start_ns) return out;
  const ImuSamples points =
      imu_measurements_between(samples, t_start_ns, t_target_ns, max_extrapolation_ns);
  out.reserve(points.size());
  for (size_t k = 0; k + 1 < points.size(); ++k) {
    const ImuSample& a = points[k];
    const ImuSample& b = points[k + 1];
    const double dt = 1e-9 * static_cast<double>(b.t_ns - a.t_ns);
    out.push_back({b.t_ns, propagate_imu_step(out.back().state, dt, 0.5 * (a.gyro + b.gyro),
                                              0.5 * (a.accel + b.accel), bias, g_w)});
  }
  return out;
}

NavState propagate_imu(const NavState& start, int64_t t_start_ns, const ImuBias& bias,
                       const ImuSamples& samples, int64_t t_target_ns, const Eigen::Vector3d& g_w,
                       int64_t max_extrapolation_ns) {
  return propagate_imu_states(start, t_start_ns, bias, samples, t_target_ns, g_w,
                              max_extrapolation_ns)
      .back()
      .state;
}

}  // namespace geoflow
