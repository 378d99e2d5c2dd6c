#include "backend/sim3_manifold.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {

Sim3Transform sim3_from_params(const double* params) {
  const Eigen::Map<const Eigen::Vector3d> t(params);
  const Eigen::Map<const Eigen::Quaterniond> q(params + 3);
  return {SE3(q, t), std::exp(params[7])};  // SE3 normalises q
}

void sim3_to_params(const Sim3Transform& S, double* params) {
  Eigen::Map<Eigen::Vector3d> t_out(params);
  t_out = S.T_target_source.translation();
  Eigen::Map<Eigen::Quaterniond> q_out(params + 3);
  q_out = S.T_target_source.quaternion();
  params[7] = std::log(S.scale);
}

Sim3Params sim3_to_params(const Sim3Transform& S) {
  Sim3Params p;
  sim3_to_params(S, p.data());
  return p;
}

bool Sim3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Vector7d> d(delta);
  sim3_to_params(sim3_boxplus(sim3_from_params(x), d), x_plus_delta);
  return true;
}

bool Sim3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  // t' = t + s R rho, q' = q ⊗ Exp(phi) (dq/dphi = 0.5 [qw I + [qv]x; -qv^T]), log s' = log s +
  // sigma.
  Eigen::Map<Eigen::Matrix<double, 8, 7, Eigen::RowMajor>> J(jacobian);
  const Eigen::Map<const Eigen::Quaterniond> q_raw(x + 3);
  const Eigen::Quaterniond q = q_raw.normalized();
  const Eigen::Vector3d qv = q.vec();
  J.setZero();
  J.topLeftCorner<3, 3>() = std::exp(x[7]) * q.toRotationMatrix();
  J.block<3, 3>(3, 3) = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + skew(qv));
  J.block<1, 3>(6, 3) = -0.5 * qv.transpose();
  J(7, 6) = 1.0;
  return true;
}

bool Sim3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vector7d> d_out(y_minus_x);
  d_out = sim3_boxminus(sim3_from_params(x), sim3_from_params(y));
  return true;
}

Eigen::Matrix<double, 7, 8> sim3_minus_jacobian(const double* x) {
  // rho = R^T (t_y - t_x) / s, phi = 2 vec(q_x^* ⊗ q_y) + O(2), sigma = log s_y - log s_x. The
  // quaternion rows are orthogonal to q, so a non-unit q only adds the factor 1/|q|.
  const Eigen::Map<const Eigen::Quaterniond> q_raw(x + 3);
  const double inv_norm = 1.0 / q_raw.norm();
  const Eigen::Quaterniond q = q_raw.normalized();
  const Eigen::Vector3d qv = q.vec();
  Eigen::Matrix<double, 7, 8> J = Eigen::Matrix<double, 7, 8>::Zero();
  J.topLeftCorner<3, 3>() = std::exp(-x[7]) * q.toRotationMatrix().transpose();
  J.block<3, 3>(3, 3) = 2.0 * inv_norm * (q.w() * Eigen::Matrix3d::Identity() - skew(qv));
  J.block<3, 1>(3, 6) = -2.0 * inv_norm * qv;
  J(6, 7) = 1.0;
  return J;
}

bool Sim3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 8, Eigen::RowMajor>> J_out(jacobian);
  J_out = sim3_minus_jacobian(x);
  return true;
}

}  // namespace geoflow
