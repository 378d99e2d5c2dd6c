#include "backend/se3_manifold.h"

#include "geometry/so3.h"

namespace geoflow {

SE3 pose_from_params(const double* params) {
  const Eigen::Map<const Eigen::Vector3d> t(params);
  const Eigen::Map<const Eigen::Quaterniond> q(params + 3);
  return SE3(q, t);  // the constructor normalises q
}

void pose_to_params(const SE3& pose, double* params) {
  Eigen::Map<Eigen::Vector3d> t_out(params);
  t_out = pose.translation();
  Eigen::Map<Eigen::Quaterniond> q_out(params + 3);
  q_out = pose.quaternion();
}

PoseParams pose_to_params(const SE3& pose) {
  PoseParams p;
  pose_to_params(pose, p.data());
  return p;
}

bool SE3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Vector6d> d(delta);
  pose_to_params(pose_from_params(x).boxplus(d), x_plus_delta);
  return true;
}

bool SE3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  // t' = t + R Jl(phi) rho  ->  dt/drho = R, dt/dphi = 0 at δ = 0.
  // q' = q ⊗ [phi/2; 1]     ->  dq/dphi = 0.5 [qw I + [qv]x; -qv^T].
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  const Eigen::Map<const Eigen::Quaterniond> q_raw(x + 3);
  const Eigen::Quaterniond q = q_raw.normalized();
  const Eigen::Vector3d qv = q.vec();
  J.setZero();
  J.topLeftCorner<3, 3>() = q.toRotationMatrix();
  J.block<3, 3>(3, 3) = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + skew(qv));
  J.block<1, 3>(6, 3) = -0.5 * qv.transpose();
  return true;
}

bool SE3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vector6d> d_out(y_minus_x);
  d_out = pose_from_params(x).boxminus(pose_from_params(y));
  return true;
}

Eigen::Matrix<double, 6, 7> se3_minus_jacobian(const double* x) {
  // rho = R^T (t_y - t_x) + O(2), phi = 2 vec(q_x^* ⊗ q_y) + O(2).
  // The rows for q are orthogonal to q, so at a non-unit q the derivative of the
  // normalisation only adds the factor 1/|q|.
  const Eigen::Map<const Eigen::Quaterniond> q_raw(x + 3);
  const double inv_norm = 1.0 / q_raw.norm();
  const Eigen::Quaterniond q = q_raw.normalized();
  const Eigen::Vector3d qv = q.vec();
  Eigen::Matrix<double, 6, 7> J = Eigen::Matrix<double, 6, 7>::Zero();
  J.topLeftCorner<3, 3>() = q.toRotationMatrix().transpose();
  J.block<3, 3>(3, 3) = 2.0 * inv_norm * (q.w() * Eigen::Matrix3d::Identity() - skew(qv));
  J.block<3, 1>(3, 6) = -2.0 * inv_norm * qv;
  return J;
}

bool SE3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J_out(jacobian);
  J_out = se3_minus_jacobian(x);
  return true;
}

}  // namespace geoflow
