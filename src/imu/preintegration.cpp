#include "imu/preintegration.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/rotation_integrals.h"

namespace geoflow {
namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void check_noise(const ImuNoise& noise) {
  const double values[] = {noise.gyroscope_noise_density, noise.gyroscope_random_walk,
                           noise.accelerometer_noise_density, noise.accelerometer_random_walk};
  for (double v : values) {
    if (!std::isfinite(v) || v < 0.0) {
      throw Error("PreintegratedImu: IMU noise densities must be finite and >= 0, got " +
                  std::to_string(v));
    }
  }
}

}  // namespace

PreintegratedImu::PreintegratedImu(const ImuBias& linearization_bias, const ImuNoise& noise)
    : bias_(linearization_bias), noise_(noise) {
  if (!finite(bias_.b_g) || !finite(bias_.b_a)) {
    throw Error("PreintegratedImu: linearisation bias is not finite");
  }
  check_noise(noise_);
}

void PreintegratedImu::reset_state() {
  dt_ = 0.0;
  delta_R_.setIdentity();
  delta_v_.setZero();
  delta_p_.setZero();
  dR_dbg_.setZero();
  dv_dbg_.setZero();
  dv_dba_.setZero();
  dp_dbg_.setZero();
  dp_dba_.setZero();
  covariance_.setZero();
}

void PreintegratedImu::integrate(double dt, const Eigen::Vector3d& gyro,
                                 const Eigen::Vector3d& accel) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw Error("PreintegratedImu::integrate: step length must be finite and > 0, got " +
                std::to_string(dt) + " s");
  }
  if (!finite(gyro) || !finite(accel)) {
    throw Error("PreintegratedImu::integrate: measurement is not finite");
  }
  const ImuStep step{dt, gyro, accel};
  steps_.push_back(step);
  propagate(step);
  time_range_valid_ = false;
  t_start_ns_.reset();
  t_end_ns_.reset();
}

void PreintegratedImu::add_samples(const ImuSamples& samples, int64_t t_start_ns,
                                   int64_t t_end_ns, int64_t max_extrapolation_ns) {
  if (time_range_valid_ && t_end_ns_ && *t_end_ns_ != t_start_ns) {
    throw Error("PreintegratedImu::add_samples: interval starts at " +
                std::to_string(t_start_ns) + " ns but the pre-integration ends at " +
                std::to_string(*t_end_ns_) + " ns (intervals must be contiguous)");
  }
  const ImuSamples points =
      imu_measurements_between(samples, t_start_ns, t_end_ns, max_extrapolation_ns);
  // Validate every step before changing any state.
  std::vector<ImuStep> new_steps;
  new_steps.reserve(points.size());
  for (size_t k = 0; k + 1 < points.size(); ++k) {
    const ImuSample& a = points[k];
    const ImuSample& b = points[k + 1];
    const ImuStep step{1e-9 * static_cast<double>(b.t_ns - a.t_ns), 0.5 * (a.gyro + b.gyro),
                       0.5 * (a.accel + b.accel)};
    if (!finite(step.gyro) || !finite(step.accel)) {
      throw Error("PreintegratedImu::add_samples: IMU sample near t=" + std::to_string(a.t_ns) +
                  " ns is not finite");
    }
    new_steps.push_back(step);
  }
  for (const ImuStep& step : new_steps) {
    steps_.push_back(step);
    propagate(step);
  }
  if (time_range_valid_) {
    if (!t_start_ns_) t_start_ns_ = t_start_ns;
    t_end_ns_ = t_end_ns;
  }
}

void PreintegratedImu::merge(const PreintegratedImu& next) {
  const bool ranges_known = time_range_valid_ && next.time_range_valid_ && t_end_ns_ &&
                            next.t_start_ns_;
  if (ranges_known && *t_end_ns_ != *next.t_start_ns_) {
    throw Error("PreintegratedImu::merge: the next interval starts at " +
                std::to_string(*next.t_start_ns_) + " ns but this one ends at " +
                std::to_string(*t_end_ns_) + " ns");
  }
  const bool was_empty = steps_.empty();
  for (const ImuStep& step : next.steps_) {
    steps_.push_back(step);
    propagate(step);
  }
  if (was_empty && time_range_valid_) {
    time_range_valid_ = next.time_range_valid_;
    t_start_ns_ = next.t_start_ns_;
    t_end_ns_ = next.t_end_ns_;
  } else if (ranges_known) {
    t_end_ns_ = next.t_end_ns_;
  } else if (!next.steps_.empty()) {
    time_range_valid_ = false;
    t_start_ns_.reset();
    t_end_ns_.reset();
  }
}

void PreintegratedImu::reintegrate(const ImuBias& new_bias) {
  if (!finite(new_bias.b_g) || !finite(new_bias.b_a)) {
    throw Error("PreintegratedImu::reintegrate: bias is not finite");
  }
  bias_ = new_bias;
  reset_state();
  for (const ImuStep& step : steps_) propagate(step);
}

bool PreintegratedImu::needs_reintegration(const ImuBias& bias, double gyro_threshold,
                                           double accel_threshold) const {
  return (bias.b_g - bias_.b_g).norm() > gyro_threshold ||
         (bias.b_a - bias_.b_a).norm() > accel_threshold;
}

// One step with (w, a) = (gyro - b_g, accel - b_a) constant over dt, phi = w dt:
//   dR' = dR Exp(phi),  dv' = dv + dR Jl(phi) a dt,  dp' = dp + dv dt + dR H(phi) a dt^2.
// The bias Jacobians and the error-state transition A follow by differentiating these exactly
// (a bias change db_g moves phi by -db_g dt, db_a moves a by -db_a).
void PreintegratedImu::propagate(const ImuStep& step) {
  const double dt = step.dt, dt2 = dt * dt, dt3 = dt2 * dt;
  const Eigen::Vector3d w = step.gyro - bias_.b_g;
  const Eigen::Vector3d a = step.accel - bias_.b_a;
  const Eigen::Vector3d phi = w * dt;
  const Eigen::Matrix3d E = so3_exp(phi);
  const Eigen::Matrix3d Jr = so3_right_jacobian(phi);
  const Eigen::Matrix3d Jl = so3_left_jacobian(phi);
  const Eigen::Matrix3d H = so3_double_integral(phi);
  const Eigen::Vector3d f = Jl * a;  // velocity increment direction per dt
  const Eigen::Vector3d h = H * a;   // position increment direction per dt^2
  const Eigen::Matrix3d df_dphi = so3_left_jacobian_times_vector_derivative(phi, a);
  const Eigen::Matrix3d dh_dphi = so3_double_integral_times_vector_derivative(phi, a);
  const Eigen::Matrix3d& R = delta_R_;  // rotation at the start of the step

  // Columns of the transition for a bias error (same as the noise input, up to sign).
  Eigen::Matrix<double, 9, 3> G_g, G_a;
  G_g << -Jr * dt, -R * df_dphi * dt2, -R * dh_dphi * dt3;
  G_a << Eigen::Matrix3d::Zero(), -R * Jl * dt, -R * H * dt2;

  Matrix15d A = Matrix15d::Identity();
  A.block<3, 3>(0, 0) = E.transpose();
  A.block<3, 3>(3, 0) = -R * skew(f) * dt;
  A.block<3, 3>(6, 0) = -R * skew(h) * dt2;
  A.block<3, 3>(6, 3) = Eigen::Matrix3d::Identity() * dt;
  A.block<9, 3>(0, 9) = G_g;
  A.block<9, 3>(0, 12) = G_a;

  // Discrete white noise of a step: variance density^2 / dt per axis.
  const double var_g = noise_.gyroscope_noise_density * noise_.gyroscope_noise_density / dt;
  const double var_a =
      noise_.accelerometer_noise_density * noise_.accelerometer_noise_density / dt;
  Matrix15d P = A * covariance_ * A.transpose();
  P.topLeftCorner<9, 9>() += var_g * G_g * G_g.transpose() + var_a * G_a * G_a.transpose();
  P.block<3, 3>(9, 9).diagonal().array() +=
      noise_.gyroscope_random_walk * noise_.gyroscope_random_walk * dt;
  P.block<3, 3>(12, 12).diagonal().array() +=
      noise_.accelerometer_random_walk * noise_.accelerometer_random_walk * dt;
  covariance_ = P;

  // Bias Jacobians (use dR_dbg and dv_dbg of the step start).
  dp_dbg_ += dv_dbg_ * dt - R * skew(h) * dR_dbg_ * dt2 - R * dh_dphi * dt3;
  dp_dba_ += dv_dba_ * dt - R * H * dt2;
  dv_dbg_ += -R * skew(f) * dR_dbg_ * dt - R * df_dphi * dt2;
  dv_dba_ += -R * Jl * dt;
  dR_dbg_ = E.transpose() * dR_dbg_ - Jr * dt;

  delta_p_ += delta_v_ * dt + R * h * dt2;
  delta_v_ += R * f * dt;
  delta_R_ = Eigen::Quaterniond(R * E).normalized().toRotationMatrix();
  dt_ += dt;
}

Eigen::Matrix3d PreintegratedImu::corrected_delta_R(const ImuBias& bias) const {
  return delta_R_ * so3_exp(dR_dbg_ * (bias.b_g - bias_.b_g));
}

Eigen::Vector3d PreintegratedImu::corrected_delta_v(const ImuBias& bias) const {
  return delta_v_ + dv_dbg_ * (bias.b_g - bias_.b_g) + dv_dba_ * (bias.b_a - bias_.b_a);
}

Eigen::Vector3d PreintegratedImu::corrected_delta_p(const ImuBias& bias) const {
  return delta_p_ + dp_dbg_ * (bias.b_g - bias_.b_g) + dp_dba_ * (bias.b_a - bias_.b_a);
}

NavState PreintegratedImu::predict(const SE3& T_w_b_i, const Eigen::Vector3d& v_i,
                                   const ImuBias& bias, const Eigen::Vector3d& g_w) const {
  const Eigen::Matrix3d R_i = T_w_b_i.rotation();
  const Eigen::Vector3d& p_i = T_w_b_i.translation();
  NavState out;
  out.T_w_b = SE3(so3_normalize(R_i * corrected_delta_R(bias)),
                  p_i + v_i * dt_ + 0.5 * g_w * dt_ * dt_ + R_i * corrected_delta_p(bias));
  out.v_w = v_i + g_w * dt_ + R_i * corrected_delta_v(bias);
  return out;
}

namespace {

// Eigen-decomposition of the symmetrised covariance with eigenvalues floored (see header).
Eigen::SelfAdjointEigenSolver<Matrix15d> floored_eigen(const Matrix15d& covariance,
                                                       Eigen::Matrix<double, 15, 1>* values) {
  Eigen::SelfAdjointEigenSolver<Matrix15d> eig(covariance);
  if (eig.info() != Eigen::Success) {
    throw Error("PreintegratedImu: covariance eigen-decomposition failed");
  }
  const double largest = eig.eigenvalues().maxCoeff();
  if (!(largest > 0.0) || !std::isfinite(largest)) {
    throw Error(
        "PreintegratedImu: covariance is zero or not finite (nothing integrated or zero noise)");
  }
  *values = eig.eigenvalues().cwiseMax(1e-12 * largest);
  return eig;
}

}  // namespace

Matrix15d PreintegratedImu::information() const {
  Eigen::Matrix<double, 15, 1> values;
  const auto eig = floored_eigen(covariance(), &values);
  const Matrix15d V = eig.eigenvectors();
  Matrix15d info = V * values.cwiseInverse().asDiagonal() * V.transpose();
  return 0.5 * (info + info.transpose());
}

Matrix15d PreintegratedImu::sqrt_information() const {
  Eigen::Matrix<double, 15, 1> values;
  const auto eig = floored_eigen(covariance(), &values);
  return values.cwiseSqrt().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace geoflow
