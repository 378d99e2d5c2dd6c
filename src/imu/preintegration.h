// On-manifold IMU pre-integration between two keyframes (Forster et al., TRO 2017): dR, dv, dp,
// first-order bias Jacobians and the 15x15 covariance, with the raw steps kept for re-integration.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/se3.h"
#include "imu/imu_interpolation.h"
#include "imu/imu_types.h"

namespace geoflow {

struct ImuBias {
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();  // gyroscope bias, rad/s
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();  // accelerometer bias, m/s^2
};

// A body pose and world-frame velocity at one instant.
struct NavState {
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
};

using Matrix15d = Eigen::Matrix<double, 15, 15>;

// One integration step: its length and the (already averaged) raw measurement over it.
struct ImuStep {
  double dt = 0.0;                                  // s
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // raw, bias not removed
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // raw, bias not removed
};

// Pre-integrated measurement of the interval [i, j] in body frame i, for the bias it was
// linearised at. Each step holds (gyro - b_g, accel - b_a) constant and integrates that exactly
// (rotation, velocity and position in closed form); with midpoint-averaged samples the scheme is
// second-order accurate in the sample period.
//
// Covariance: error state [dphi, dv, dp, db_g, db_a] (15), the order of imu_residual. It is the
// covariance of imu_residual at the true states: white measurement noise (discrete variance
// density^2 / dt for a step of length dt) and the bias random walk over the interval, whose
// effect on dphi, dv, dp is included through the bias columns of the transition.
class PreintegratedImu {
 public:
  PreintegratedImu() = default;
  PreintegratedImu(const ImuBias& linearization_bias, const ImuNoise& noise);

  // One step of length dt (s, > 0) with the measurement already averaged over it (midpoint).
  void integrate(double dt, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);

  // Integrates the samples over [t_start_ns, t_end_ns] with midpoint steps, interpolating the
  // measurement linearly at both ends (see imu_measurements_between). Successive calls must be
  // contiguous (t_start_ns == the previous t_end_ns); geoflow::Error otherwise.
  void add_samples(const ImuSamples& samples, int64_t t_start_ns, int64_t t_end_ns,
                   int64_t max_extrapolation_ns = kDefaultMaxImuExtrapolationNs);

  // Appends the next interval (j -> k) so this one covers i -> k: its raw steps are integrated
  // with this object's linearisation bias and noise. Used when the keyframe j is culled.
  void merge(const PreintegratedImu& next);

  // Re-integrates all raw steps at a new linearisation bias (for large bias changes).
  void reintegrate(const ImuBias& new_bias);
  // True when the bias moved further from the linearisation bias than the first-order
  // correction should be trusted for (per-sensor Euclidean norms).
  bool needs_reintegration(const ImuBias& bias, double gyro_threshold = 1e-2,
                           double accel_threshold = 1e-1) const;

  // First-order bias correction without re-integration (Forster eq. 44).
  Eigen::Matrix3d corrected_delta_R(const ImuBias& bias) const;
  Eigen::Vector3d corrected_delta_v(const ImuBias& bias) const;
  Eigen::Vector3d corrected_delta_p(const ImuBias& bias) const;

  // State j predicted from state i (gravity g_w in the world frame, e.g. (0, 0, -9.81)):
  //   R_j = R_i dR(b),  v_j = v_i + g dt + R_i dv(b),  p_j = p_i + v_i dt + g dt^2 / 2 + R_i dp(b).
  NavState predict(const SE3& T_w_b_i, const Eigen::Vector3d& v_i, const ImuBias& bias,
                   const Eigen::Vector3d& g_w) const;

  double dt() const { return dt_; }  // total integrated time, s
  const Eigen::Matrix3d& delta_R() const { return delta_R_; }
  const Eigen::Vector3d& delta_v() const { return delta_v_; }
  const Eigen::Vector3d& delta_p() const { return delta_p_; }
  // Bias Jacobians at the linearisation bias: dR(b) ~= dR Exp(dR_dbg (b_g - b_g0)), and
  // dv(b) ~= dv + dv_dbg db_g + dv_dba db_a (likewise dp).
  const Eigen::Matrix3d& dR_dbg() const { return dR_dbg_; }
  const Eigen::Matrix3d& dv_dbg() const { return dv_dbg_; }
  const Eigen::Matrix3d& dv_dba() const { return dv_dba_; }
  const Eigen::Matrix3d& dp_dbg() const { return dp_dbg_; }
  const Eigen::Matrix3d& dp_dba() const { return dp_dba_; }

  Matrix15d covariance() const { return 0.5 * (covariance_ + covariance_.transpose()); }
  // Inverse of the covariance through its eigen-decomposition, with eigenvalues floored at
  // 1e-12 of the largest (noise-free axes would otherwise make it infinite). Throws
  // geoflow::Error when the covariance is zero (nothing integrated, or zero noise densities).
  Matrix15d information() const;
  // S with S^T S = information(): the whitening matrix for a residual (cost |S r|^2).
  Matrix15d sqrt_information() const;

  const ImuBias& linearization_bias() const { return bias_; }
  const ImuNoise& noise() const { return noise_; }
  const std::vector<ImuStep>& steps() const { return steps_; }
  // Interval covered by add_samples; empty once integrate() has been called directly.
  std::optional<int64_t> t_start_ns() const { return t_start_ns_; }
  std::optional<int64_t> t_end_ns() const { return t_end_ns_; }

 private:
  void reset_state();
  void propagate(const ImuStep& step);

  ImuBias bias_;
  ImuNoise noise_;
  std::vector<ImuStep> steps_;
  std::optional<int64_t> t_start_ns_, t_end_ns_;
  bool time_range_valid_ = true;

  double dt_ = 0.0;
  Eigen::Matrix3d delta_R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d delta_v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dR_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dba_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dba_ = Eigen::Matrix3d::Zero();
  Matrix15d covariance_ = Matrix15d::Zero();
};

}  // namespace geoflow
