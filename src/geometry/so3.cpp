#include "geometry/so3.h"

#include <Eigen/SVD>
#include <cmath>

namespace geoflow {
namespace {
constexpr double kSmallAngle = 1e-8;
// Below this angle the Jacobian coefficients use their Taylor series (truncation < 1e-20).
constexpr double kSeriesAngle = 1e-2;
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

// Jr(phi) = I - a W + b W^2 with a = (1 - cos t) / t^2, b = (t - sin t) / t^3.
// a is written as 2 sin^2(t/2) / t^2: 1 - cos t cancels catastrophically for small t, which
// used to cost ~1e-11 absolute accuracy at t = 1e-5. Below kSeriesAngle both use their series.
Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  double a, b;
  if (theta < kSeriesAngle) {
    const double t2 = theta * theta;
    a = 0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 / 40320.0));
    b = 1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0 - t2 / 362880.0));
  } else {
    const double t2 = theta * theta;
    const double s_half = std::sin(0.5 * theta);
    a = 2.0 * s_half * s_half / t2;
    b = (theta - std::sin(theta)) / (t2 * theta);
  }
  return Eigen::Matrix3d::Identity() - a * W + b * W * W;
}

// Jr^-1(phi) = I + W / 2 + c W^2 with c = 1 / t^2 - cot(t/2) / (2 t). The cotangent form
// replaces (1 + cos t) / sin t, whose numerator loses ~1e-10 relative accuracy near t = pi.
Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  double c;
  if (theta < kSeriesAngle) {
    const double t2 = theta * theta;
    c = 1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 / 1209600.0));
  } else {
    const double half = 0.5 * theta;
    c = 1.0 / (theta * theta) - std::cos(half) / (2.0 * theta * std::sin(half));
  }
  return Eigen::Matrix3d::Identity() + 0.5 * W + c * W * W;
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
