#include "geometry/se3.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {
namespace {

// sum_k (-1)^k t2^k term(k) for k = 0..terms-1, the Taylor series used for small angles.
template <typename Term>
double alternating_series(double t2, int terms, const Term& term) {
  double sum = 0.0, power = 1.0;
  for (int k = 0; k < terms; ++k) {
    sum += (k % 2 == 0 ? 1.0 : -1.0) * power * term(k);
    power *= t2;
  }
  return sum;
}

double factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

// The Q(rho, phi) block of the SE(3) left Jacobian (Barfoot, "State Estimation for Robotics",
// eq. 7.86), all three terms added. The closed forms of c2 and c3 cancel catastrophically for
// small angles (error ~ eps / t^4), so below 0.5 rad they use 10 series terms (error < 1e-17).
Eigen::Matrix3d se3_left_q(const Eigen::Vector3d& rho, const Eigen::Vector3d& phi) {
  const Eigen::Matrix3d P = skew(phi);
  const Eigen::Matrix3d Rh = skew(rho);
  const double th = phi.norm();
  double c1, c2, c3;
  if (th < 0.5) {
    const double t2 = th * th;
    c1 = alternating_series(t2, 10, [](int k) { return 1.0 / factorial(2 * k + 3); });
    c2 = alternating_series(t2, 10, [](int k) { return 1.0 / factorial(2 * k + 4); });
    c3 = alternating_series(t2, 10, [](int k) { return (k + 1.0) / factorial(2 * k + 5); });
  } else {
    const double t2 = th * th, t3 = t2 * th, t4 = t3 * th, t5 = t4 * th;
    const double s = std::sin(th), c = std::cos(th);
    c1 = (th - s) / t3;                             // (t - sin t) / t^3
    c2 = (t2 + 2.0 * c - 2.0) / (2.0 * t4);         // (t^2 + 2 cos t - 2) / (2 t^4)
    c3 = (2.0 * th - 3.0 * s + th * c) / (2.0 * t5);  // (2 t - 3 sin t + t cos t) / (2 t^5)
  }
  const Eigen::Matrix3d PR = P * Rh, RP = Rh * P, PRP = PR * P;
  return 0.5 * Rh + c1 * (PR + RP + PRP) + c2 * (P * PR + RP * P - 3.0 * PRP) +
         c3 * (PRP * P + P * PRP);
}

}  // namespace

SE3 SE3::exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  return SE3(so3_exp_quat(phi), so3_left_jacobian(phi) * rho);
}

Vector6d SE3::log() const {
  const Eigen::Vector3d phi = so3_log(q_);
  Vector6d xi;
  xi.head<3>() = so3_left_jacobian_inverse(phi) * t_;
  xi.tail<3>() = phi;
  return xi;
}

Eigen::Matrix4d SE3::matrix() const {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = rotation();
  M.topRightCorner<3, 1>() = t_;
  return M;
}

Eigen::Isometry3d SE3::isometry() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation();
  T.translation() = t_;
  return T;
}

SE3 SE3::inverse() const {
  const Eigen::Quaterniond qi = q_.conjugate();
  return SE3(qi, -(qi * t_));
}

Matrix6d SE3::adjoint() const {
  Matrix6d A = Matrix6d::Zero();
  const Eigen::Matrix3d R = rotation();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = skew(t_) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

Matrix6d se3_left_jacobian(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  const Eigen::Matrix3d Jl = so3_left_jacobian(phi);
  Matrix6d J = Matrix6d::Zero();
  J.topLeftCorner<3, 3>() = Jl;
  J.topRightCorner<3, 3>() = se3_left_q(rho, phi);
  J.bottomRightCorner<3, 3>() = Jl;
  return J;
}

Matrix6d se3_left_jacobian_inverse(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  const Eigen::Matrix3d Jli = so3_left_jacobian_inverse(phi);
  Matrix6d J = Matrix6d::Zero();
  J.topLeftCorner<3, 3>() = Jli;
  J.topRightCorner<3, 3>() = -Jli * se3_left_q(rho, phi) * Jli;
  J.bottomRightCorner<3, 3>() = Jli;
  return J;
}

Matrix6d se3_right_jacobian(const Vector6d& xi) { return se3_left_jacobian(-xi); }

Matrix6d se3_right_jacobian_inverse(const Vector6d& xi) { return se3_left_jacobian_inverse(-xi); }

}  // namespace geoflow
