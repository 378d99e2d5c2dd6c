#include "imu/rotation_integrals.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {
namespace {

// Below this angle the closed forms lose digits to cancellation (the derivative coefficients
// divide by up to theta^6), so the power series are summed instead; above it they converge slowly
// and the closed forms are accurate.
constexpr double kSeriesAngle = 1.0;

// A matrix function M(phi) = c0 I + c1 [phi]x + c2 [phi]x^2 with scalar coefficients of theta,
// plus dc1/dtheta / theta and dc2/dtheta / theta for the derivative of M(phi) a.
struct Coefficients {
  double c0, c1, c2, dc1_over_theta, dc2_over_theta;
};

// c(t) = sum_m (-1)^m t^(2m) / (2m + k)!  and  c'(t) / t = sum_m>=1 (-1)^m 2m t^(2m-2) / (2m + k)!.
// For t < 1 the terms shrink by at least t^2 / 12 each: 12 terms reach double precision.
void series(double t2, int k, double* c, double* dc_over_t) {
  double factorial = 1.0;
  for (int n = 2; n <= k; ++n) factorial *= n;
  double power = 1.0;  // t^(2m)
  double power_prev = 0.0;  // t^(2m-2)
  *c = 0.0;
  *dc_over_t = 0.0;
  for (int m = 0; m < 12; ++m) {
    if (m > 0) {
      factorial *= static_cast<double>((2 * m + k - 1) * (2 * m + k));
      power_prev = power;
      power *= t2;
    }
    const double sign = (m % 2 == 0) ? 1.0 : -1.0;
    *c += sign * power / factorial;
    if (m > 0) *dc_over_t += sign * 2.0 * m * power_prev / factorial;
  }
}

// Jl(phi) = I + (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2.
Coefficients left_jacobian_coefficients(double t) {
  Coefficients c;
  c.c0 = 1.0;
  const double t2 = t * t;
  if (t < kSeriesAngle) {
    series(t2, 2, &c.c1, &c.dc1_over_theta);
    series(t2, 3, &c.c2, &c.dc2_over_theta);
  } else {
    const double s = std::sin(t), co = std::cos(t);
    const double t3 = t2 * t, t4 = t2 * t2, t5 = t4 * t;
    c.c1 = (1.0 - co) / t2;
    c.c2 = (t - s) / t3;
    c.dc1_over_theta = (t * s - 2.0 * (1.0 - co)) / t4;
    c.dc2_over_theta = (t * (1.0 - co) - 3.0 * (t - s)) / t5;
  }
  return c;
}

// H(phi) = 1/2 I + (t - sin t)/t^3 [phi]x + (t^2/2 + cos t - 1)/t^4 [phi]x^2.
Coefficients double_integral_coefficients(double t) {
  Coefficients c;
  c.c0 = 0.5;
  const double t2 = t * t;
  if (t < kSeriesAngle) {
    series(t2, 3, &c.c1, &c.dc1_over_theta);
    series(t2, 4, &c.c2, &c.dc2_over_theta);
  } else {
    const double s = std::sin(t), co = std::cos(t);
    const double t3 = t2 * t, t4 = t2 * t2, t5 = t4 * t, t6 = t4 * t2;
    const double n2 = 0.5 * t2 + co - 1.0;
    c.c1 = (t - s) / t3;
    c.c2 = n2 / t4;
    c.dc1_over_theta = (t * (1.0 - co) - 3.0 * (t - s)) / t5;
    c.dc2_over_theta = (t * (t - s) - 4.0 * n2) / t6;
  }
  return c;
}

Eigen::Matrix3d matrix_from(const Coefficients& c, const Eigen::Vector3d& phi) {
  const Eigen::Matrix3d W = skew(phi);
  return c.c0 * Eigen::Matrix3d::Identity() + c.c1 * W + c.c2 * W * W;
}

// d/dphi of (c0 I + c1(t) [phi]x + c2(t) [phi]x^2) a, with t = |phi| and dt/dphi = phi^T / t.
Eigen::Matrix3d derivative_from(const Coefficients& c, const Eigen::Vector3d& phi,
                                const Eigen::Vector3d& a) {
  const Eigen::Vector3d wa = phi.cross(a);
  const Eigen::Vector3d wwa = phi.cross(wa);
  // d([phi]x a)/dphi = -[a]x;  d([phi]x^2 a)/dphi = phi a^T + (phi.a) I - 2 a phi^T.
  const Eigen::Matrix3d d_wwa =
      phi * a.transpose() + phi.dot(a) * Eigen::Matrix3d::Identity() - 2.0 * a * phi.transpose();
  return -c.c1 * skew(a) + c.c2 * d_wwa + c.dc1_over_theta * wa * phi.transpose() +
         c.dc2_over_theta * wwa * phi.transpose();
}

}  // namespace

Eigen::Matrix3d so3_double_integral(const Eigen::Vector3d& phi) {
  return matrix_from(double_integral_coefficients(phi.norm()), phi);
}

Eigen::Matrix3d so3_left_jacobian_times_vector_derivative(const Eigen::Vector3d& phi,
                                                          const Eigen::Vector3d& a) {
  return derivative_from(left_jacobian_coefficients(phi.norm()), phi, a);
}

Eigen::Matrix3d so3_double_integral_times_vector_derivative(const Eigen::Vector3d& phi,
                                                            const Eigen::Vector3d& a) {
  return derivative_from(double_integral_coefficients(phi.norm()), phi, a);
}

}  // namespace geoflow
