#include "geometry/so3.h"

#include <Eigen/SVD>
#include <cmath>

namespace geoflow {
namespace {
constexpr double kSmallAngle = 1e-8;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Eigen::Quaterniond so3_exp_quat(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const double half = 0.5 * theta;
  double real, imag_factor;
  if (theta < 1e-5) {
    // Taylor series of cos(t/2) and sin(t/2)/t keep full precision near zero.
    const double t2 = theta * theta;
    real = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
    imag_factor = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
  } else {
    real = std::cos(half);
    imag_factor = std::sin(half) / theta;
  }
  Eigen::Quaterniond q(real, imag_factor * phi.x(), imag_factor * phi.y(), imag_factor * phi.z());
  q.normalize();
  return q;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi) { return so3_exp_quat(phi).toRotationMatrix(); }

Eigen::Vector3d so3_log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  // Choose the hemisphere with w >= 0 so the angle lies in [0, pi].
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < kSmallAngle) {
    // theta ~= 2 s, and 2 atan2(s, w) / s ~= 2 / w (1 - s^2 / (3 w^2)).
    const double w = q.w();
    return (2.0 / w - 2.0 * s * s / (3.0 * w * w * w)) * v;
  }
  const double theta = 2.0 * std::atan2(s, q.w());
  return (theta / s) * v;
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) { return so3_log(Eigen::Quaterniond(R)); }

Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < 1e-5) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + 0.5 * W +
         (1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta))) * W * W;
}

Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& phi) { return so3_right_jacobian(-phi); }

Eigen::Matrix3d so3_left_jacobian_inverse(const Eigen::Vector3d& phi) {
  return so3_right_jacobian_inverse(-phi);
}

Eigen::Matrix3d so3_normalize(const Eigen::Matrix3d& R) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d out = svd.matrixU() * svd.matrixV().transpose();
  if (out.determinant() < 0.0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1.0;
    out = U * svd.matrixV().transpose();
  }
  return out;
}

}  // namespace geoflow
