#include "backend/prior_factors.h"

#include "backend/information.h"
#include "backend/se3_manifold.h"

namespace geoflow {

PosePriorFactor::PosePriorFactor(const SE3& T_prior, const Matrix6d& information)
    : T_prior_inverse_(T_prior.inverse()), sqrt_info_(sqrt_information<6>(information)) {}

bool PosePriorFactor::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  const Vector6d e = (T_prior_inverse_ * pose_from_params(parameters[0])).log();
  Eigen::Map<Vector6d> r_out(residuals);
  r_out = sqrt_info_ * e;
  if (jacobians && jacobians[0]) {
    // log(E exp(d)) ~ e + Jr^-1(e) d.
    const Matrix6d J = sqrt_info_ * se3_right_jacobian_inverse(e);
    lift_pose_jacobian<6>(J, parameters[0], jacobians[0]);
  }
  return true;
}

VelocityBiasPriorFactor::VelocityBiasPriorFactor(const Vector9d& prior, const Matrix9d& information)
    : prior_(prior), sqrt_info_(sqrt_information<9>(information)) {}

bool VelocityBiasPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  Vector9d x;
  x << Eigen::Map<const Eigen::Vector3d>(parameters[0]),
      Eigen::Map<const Eigen::Vector3d>(parameters[1]),
      Eigen::Map<const Eigen::Vector3d>(parameters[2]);
  Eigen::Map<Vector9d> r_out(residuals);
  r_out = sqrt_info_ * (x - prior_);
  if (!jacobians) return true;
  for (int b = 0; b < 3; ++b) {
    if (jacobians[b]) {
      Eigen::Map<Eigen::Matrix<double, 9, 3, Eigen::RowMajor>> J(jacobians[b]);
      J = sqrt_info_.middleCols<3>(3 * b);
    }
  }
  return true;
}

InertialStatePriorFactor::InertialStatePriorFactor(const SE3& T_prior,
                                                   const Vector9d& v_bg_ba_prior,
                                                   const Matrix15d& information)
    : T_prior_inverse_(T_prior.inverse()),
      v_bg_ba_prior_(v_bg_ba_prior),
      sqrt_info_(sqrt_information<15>(information)) {}

bool InertialStatePriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  const Vector6d e = (T_prior_inverse_ * pose_from_params(parameters[0])).log();
  Eigen::Matrix<double, 15, 1> r;
  r.head<6>() = e;
  for (int b = 0; b < 3; ++b) {
    r.segment<3>(6 + 3 * b) =
        Eigen::Map<const Eigen::Vector3d>(parameters[1 + b]) - v_bg_ba_prior_.segment<3>(3 * b);
  }
  Eigen::Map<Eigen::Matrix<double, 15, 1>> r_out(residuals);
  r_out = sqrt_info_ * r;
  if (!jacobians) return true;
  if (jacobians[0]) {
    const Eigen::Matrix<double, 15, 6> J = sqrt_info_.leftCols<6>() * se3_right_jacobian_inverse(e);
    lift_pose_jacobian<15>(J, parameters[0], jacobians[0]);
  }
  for (int b = 0; b < 3; ++b) {
    if (jacobians[1 + b]) {
      Eigen::Map<Eigen::Matrix<double, 15, 3, Eigen::RowMajor>> J(jacobians[1 + b]);
      J = sqrt_info_.middleCols<3>(6 + 3 * b);
    }
  }
  return true;
}

}  // namespace geoflow
