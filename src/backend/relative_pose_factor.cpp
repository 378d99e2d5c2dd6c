#include "backend/relative_pose_factor.h"

#include "backend/information.h"
#include "backend/se3_manifold.h"

namespace geoflow {

RelativePoseFactor::RelativePoseFactor(const SE3& T_i_j_measured, const Matrix6d& information)
    : T_j_i_measured_(T_i_j_measured.inverse()), sqrt_info_(sqrt_information<6>(information)) {}

bool RelativePoseFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const SE3 T_w_i = pose_from_params(parameters[0]);
  const SE3 T_w_j = pose_from_params(parameters[1]);
  const SE3 T_i_j = T_w_i.inverse() * T_w_j;
  const Vector6d e = (T_j_i_measured_ * T_i_j).log();
  Eigen::Map<Vector6d> r_out(residuals);
  r_out = sqrt_info_ * e;
  if (!jacobians) return true;
  // E = Tm^-1 Ti^-1 Tj. T_j exp(dj): log(E exp(dj)) ~ e + Jr^-1(e) dj.
  // T_i exp(di): E' = E exp(-Ad(T_j^-1 T_i) di), so de/ddi = -Jr^-1(e) Ad(T_i_j^-1).
  const Matrix6d Jr_inv = se3_right_jacobian_inverse(e);
  if (jacobians[0]) {
    const Matrix6d J = -sqrt_info_ * Jr_inv * T_i_j.inverse().adjoint();
    lift_pose_jacobian<6>(J, parameters[0], jacobians[0]);
  }
  if (jacobians[1]) {
    const Matrix6d J = sqrt_info_ * Jr_inv;
    lift_pose_jacobian<6>(J, parameters[1], jacobians[1]);
  }
  return true;
}

}  // namespace geoflow
