#include "geometry/se3.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {
namespace {

// The Q(rho, phi) block of the SE(3) left Jacobian (Barfoot, "State Estimation for Robotics").
Eigen::Matrix3d se3_left_q(const Eigen::Vector3d& rho, const Eigen::Vector3d& phi) {
  const Eigen::Matrix3d P = skew(phi);
  const Eigen::Matrix3d Rh = skew(rho);
  const double th = phi.norm();
  double c1, c2, c3;
  if (th < 1e-4) {
    // Series limits of the coefficients below.
    const double t2 = th * th;
    c1 = 1.0 / 6.0 - t2 / 120.0;
    c2 = 1.0 / 24.0 - t2 / 720.0;
    c3 = 1.0 / 120.0 - t2 / 2520.0;
  } else {
    const double t2 = th * th, t3 = t2 * th, t4 = t3 * th, t5 = t4 * th;
    const double s = std::sin(th), c = std::cos(th);
    c1 = (th - s) / t3;
    c2 = (t2 + 2.0 * c - 2.0) / (2.0 * t4);
    c3 = (2.0 * th - 3.0 * s + th * c) / (2.0 * t5);
  }
  return 0.5 * Rh + c1 * (P * Rh + Rh * P + P * Rh * P) -
         c2 * (P * P * Rh + Rh * P * P - 3.0 * P * Rh * P) -
         c3 * (P * Rh * P * P + P * P * Rh * P);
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
