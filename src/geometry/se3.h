// A small rigid-transform type T_a_b (p_a = T_a_b * p_b) with exp/log and right-perturbation boxplus.
// Tangent vectors are ordered [translation rho; rotation phi] (6x1), as in Sophus.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geoflow {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

class SE3 {
 public:
  SE3() : q_(Eigen::Quaterniond::Identity()), t_(Eigen::Vector3d::Zero()) {}
  SE3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : q_(q.normalized()), t_(t) {}
  SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) : q_(Eigen::Quaterniond(R).normalized()), t_(t) {}
  explicit SE3(const Eigen::Isometry3d& T) : SE3(Eigen::Matrix3d(T.linear()), T.translation()) {}

  static SE3 identity() { return SE3(); }
  // exp([rho; phi]) = [exp(phi), Jl(phi) rho; 0, 1].
  static SE3 exp(const Vector6d& xi);
  Vector6d log() const;

  const Eigen::Quaterniond& quaternion() const { return q_; }
  Eigen::Matrix3d rotation() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Vector3d& translation() { return t_; }
  void set_rotation(const Eigen::Quaterniond& q) { q_ = q.normalized(); }

  Eigen::Matrix4d matrix() const;
  Eigen::Isometry3d isometry() const;

  SE3 inverse() const;
  SE3 operator*(const SE3& other) const { return SE3(q_ * other.q_, t_ + q_ * other.t_); }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }

  // Right perturbation: this * exp(delta).
  SE3 boxplus(const Vector6d& delta) const { return *this * SE3::exp(delta); }
  // Inverse of boxplus: log(this^-1 * other).
  Vector6d boxminus(const SE3& other) const { return (inverse() * other).log(); }

  // Adjoint: T * exp(xi) * T^-1 = exp(Ad(T) xi), for [rho; phi] ordering.
  Matrix6d adjoint() const;

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d t_;
};

// Jacobians of SE(3) exp for [rho; phi] tangents: exp(xi + d) ~= exp(xi) exp(Jr(xi) d).
Matrix6d se3_right_jacobian(const Vector6d& xi);
Matrix6d se3_right_jacobian_inverse(const Vector6d& xi);
Matrix6d se3_left_jacobian(const Vector6d& xi);
Matrix6d se3_left_jacobian_inverse(const Vector6d& xi);

}  // namespace geoflow
