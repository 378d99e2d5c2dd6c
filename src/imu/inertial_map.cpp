#include "imu/inertial_map.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <memory>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/imu_residual.h"

namespace geoflow {
namespace {

// S with S^T S = inverse of the [dphi, dv, dp] marginal covariance (eigenvalues floored as in
// PreintegratedImu::information).
Eigen::Matrix<double, 9, 9> sqrt_information_9(const PreintegratedImu& pre,
                                               double vision_position_sigma) {
  Eigen::Matrix<double, 9, 9> P = pre.covariance().topLeftCorner<9, 9>();
  // Two independent noisy positions enter r_p (rotation-invariant for isotropic noise).
  P.block<3, 3>(6, 6).diagonal().array() += 2.0 * vision_position_sigma * vision_position_sigma;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(P);
  const double largest = eig.eigenvalues().maxCoeff();
  if (eig.info() != Eigen::Success || !(largest > 0.0) || !std::isfinite(largest)) {
    throw Error("inertial MAP: pre-integration covariance is zero or not finite");
  }
  const Eigen::Matrix<double, 9, 1> values = eig.eigenvalues().cwiseMax(1e-12 * largest);
  return values.cwiseSqrt().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
}

Eigen::Vector3d gravity_from(const Eigen::Matrix3d& R_w_g0, const double* theta, double G) {
  return R_w_g0 * so3_exp(Eigen::Vector3d(theta[0], theta[1], 0.0)) * Eigen::Vector3d(0, 0, -G);
}

}  // namespace

InertialEdgeCost::InertialEdgeCost(const PreintegratedImu* preintegration,
                                   const Eigen::Matrix3d& R_i, const Eigen::Matrix3d& R_j,
                                   const Eigen::Vector3d& p_vision_i,
                                   const Eigen::Vector3d& p_vision_j,
                                   const Eigen::Vector3d& offset_i,
                                   const Eigen::Vector3d& offset_j, const Eigen::Matrix3d& R_w_g0,
                                   double gravity_magnitude, double vision_position_sigma)
    : pre_(preintegration),
      R_i_(R_i),
      R_j_(R_j),
      R_w_g0_(R_w_g0),
      p_vision_i_(p_vision_i),
      p_vision_j_(p_vision_j),
      offset_i_(offset_i),
      offset_j_(offset_j),
      gravity_magnitude_(gravity_magnitude),
      sqrt_information_(sqrt_information_9(*preintegration, vision_position_sigma)) {}

bool InertialEdgeCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const double scale = std::exp(parameters[0][0]);
  const double* theta = parameters[1];
  const Eigen::Vector3d g = gravity_from(R_w_g0_, theta, gravity_magnitude_);
  const ImuBias bias{Eigen::Map<const Eigen::Vector3d>(parameters[4]),
                     Eigen::Map<const Eigen::Vector3d>(parameters[5])};
  const ImuState state_i{SE3(R_i_, scale * p_vision_i_ + offset_i_),
                         Eigen::Map<const Eigen::Vector3d>(parameters[2]), bias};
  const ImuState state_j{SE3(R_j_, scale * p_vision_j_ + offset_j_),
                         Eigen::Map<const Eigen::Vector3d>(parameters[3]), bias};
  ImuResidualJacobians J;
  const bool want = jacobians != nullptr;
  const ImuResidual r = imu_residual(*pre_, state_i, state_j, g, want ? &J : nullptr);
  Eigen::Map<Eigen::Matrix<double, 9, 1>> residual_out(residuals);
  residual_out = sqrt_information_ * r.head<9>();
  if (!want) return true;

  // Rotations are those of SE3 (normalised quaternions); use them for the chain rule too.
  const Eigen::Matrix3d Ri = state_i.T_w_b.rotation(), Rj = state_j.T_w_b.rotation();
  const Eigen::Matrix<double, 9, 9>& S = sqrt_information_;
  using Row9x3 = Eigen::Matrix<double, 9, 3, Eigen::RowMajor>;
  if (jacobians[0]) {
    // Position p = s p_vision + offset moves by s p_vision per unit log-scale; the pose
    // Jacobian columns rho are for a body-frame step, rho = R^T dp.
    const Eigen::Matrix<double, 9, 1> d =
        J.pose_i.topLeftCorner<9, 3>() * Ri.transpose() * (scale * p_vision_i_) +
        J.pose_j.topLeftCorner<9, 3>() * Rj.transpose() * (scale * p_vision_j_);
    Eigen::Map<Eigen::Matrix<double, 9, 1>> out(jacobians[0]);
    out = S * d;
  }
  if (jacobians[1]) {
    const double dt = pre_->dt();
    Eigen::Matrix<double, 9, 3> dr_dg = Eigen::Matrix<double, 9, 3>::Zero();
    dr_dg.block<3, 3>(3, 0) = -Ri.transpose() * dt;
    dr_dg.block<3, 3>(6, 0) = -0.5 * Ri.transpose() * dt * dt;
    // d/dtheta of R0 Exp(theta) e = -R0 Exp(theta) [e]x Jr(theta).
    const Eigen::Vector3d th(theta[0], theta[1], 0.0);
    const Eigen::Matrix3d dg_dtheta = -R_w_g0_ * so3_exp(th) *
                                      skew(Eigen::Vector3d(0, 0, -gravity_magnitude_)) *
                                      so3_right_jacobian(th);
    Eigen::Map<Eigen::Matrix<double, 9, 2, Eigen::RowMajor>> out(jacobians[1]);
    out = S * dr_dg * dg_dtheta.leftCols<2>();
  }
  const Eigen::Matrix<double, 15, 3> blocks[4] = {J.velocity_i, J.velocity_j,
                                                  J.gyro_bias_i + J.gyro_bias_j,
                                                  J.accel_bias_i + J.accel_bias_j};
  for (int b = 0; b < 4; ++b) {
    if (!jacobians[2 + b]) continue;
    Eigen::Map<Row9x3> out(jacobians[2 + b]);
    out = S * blocks[b].topRows<9>();
  }
  return true;
}

InertialMapSummary solve_inertial_map(const InertialWindow& window,
                                      const InertialMapSettings& settings,
                                      InertialMapEstimate* estimate) {
  const size_t n = window.R_w_b.size();
  if (n < 2 || window.preintegrations.size() + 1 != n || estimate->velocities.size() != n) {
    throw Error("inertial MAP: inconsistent window sizes");
  }
  if (!(settings.gyro_bias_prior_sigma > 0.0) || !(settings.accel_bias_prior_sigma > 0.0)) {
    throw Error("inertial MAP: bias prior sigmas must be > 0");
  }
  double log_scale = std::log(estimate->scale);
  double theta[2] = {0.0, 0.0};
  std::vector<Eigen::Vector3d> v = estimate->velocities;
  Eigen::Vector3d b_g = estimate->bias.b_g, b_a = estimate->bias.b_a;
  const Eigen::Matrix3d R_w_g0 = estimate->R_w_g;

  ceres::Problem problem;
  for (size_t k = 0; k + 1 < n; ++k) {
    problem.AddResidualBlock(
        new InertialEdgeCost(&window.preintegrations[k], window.R_w_b[k], window.R_w_b[k + 1],
                             window.p_vision[k], window.p_vision[k + 1], window.offset[k],
                             window.offset[k + 1], R_w_g0, settings.gravity_magnitude,
                             settings.vision_position_sigma),
        nullptr, &log_scale, theta, v[k].data(), v[k + 1].data(), b_g.data(), b_a.data());
  }
  ceres::Matrix Ag = ceres::Matrix::Identity(3, 3) / settings.gyro_bias_prior_sigma;
  ceres::Matrix Aa = ceres::Matrix::Identity(3, 3) / settings.accel_bias_prior_sigma;
  problem.AddResidualBlock(new ceres::NormalPrior(Ag, settings.prior_bias.b_g), nullptr,
                           b_g.data());
  problem.AddResidualBlock(new ceres::NormalPrior(Aa, settings.prior_bias.b_a), nullptr,
                           b_a.data());
  if (settings.fix_scale) problem.SetParameterBlockConstant(&log_scale);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = settings.max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  InertialMapSummary out;
  out.usable = summary.IsSolutionUsable() && std::isfinite(summary.final_cost);
  out.message = summary.message;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  if (!out.usable) return out;
  estimate->scale = std::exp(log_scale);
  estimate->R_w_g = so3_normalize(R_w_g0 * so3_exp(Eigen::Vector3d(theta[0], theta[1], 0.0)));
  estimate->velocities = v;
  estimate->bias = ImuBias{b_g, b_a};
  return out;
}

}  // namespace geoflow
