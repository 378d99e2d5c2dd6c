#include "imu/rotation_integrals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "geometry/so3.h"

namespace geoflow {
namespace {

// H(phi) = int_0^1 (1 - s) Exp(s phi) ds by composite Simpson quadrature.
Eigen::Matrix3d double_integral_by_quadrature(const Eigen::Vector3d& phi) {
  const int n = 2000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int k = 0; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    sum += w * (1.0 - s) * so3_exp(s * phi);
  }
  return sum / (3.0 * n);
}

Eigen::Matrix3d numeric_derivative(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& f,
                                   const Eigen::Vector3d& phi) {
  const double h = 1e-6;
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
    J.col(k) = (f(phi + e) - f(phi - e)) / (2.0 * h);
  }
  return J;
}

const Eigen::Vector3d kAngles[] = {Eigen::Vector3d(0.0, 0.0, 0.0),
                                   Eigen::Vector3d(0.99, 0.1, 0.0),
                                   Eigen::Vector3d(1.01 / std::sqrt(2.0), 1.01 / std::sqrt(2.0), 0.0),
                                   Eigen::Vector3d(1e-7, -2e-7, 3e-8),
                                   Eigen::Vector3d(0.003, -0.004, 0.002),
                                   Eigen::Vector3d(0.05, 0.07, -0.02),
                                   Eigen::Vector3d(0.09, 0.0, 0.0),
                                   Eigen::Vector3d(0.1, 1e-9, 0.0),
                                   Eigen::Vector3d(0.4, -0.9, 1.3),
                                   Eigen::Vector3d(2.5, 0.5, -0.5)};

TEST(RotationIntegrals, DoubleIntegralMatchesQuadrature) {
  for (const Eigen::Vector3d& phi : kAngles) {
    EXPECT_LT((so3_double_integral(phi) - double_integral_by_quadrature(phi)).norm(), 1e-12)
        << phi.transpose();
  }
}

TEST(RotationIntegrals, ContinuousAtTheSeriesSwitch) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -1).normalized();
  const Eigen::Vector3d a(0.3, -9.0, 1.0);
  const Eigen::Vector3d below = axis * (1.0 - 1e-12), above = axis * (1.0 + 1e-12);
  // The functions themselves change by ~1e-12 over this step; a jump between the two branches
  // would show far above that.
  EXPECT_LT((so3_double_integral(below) - so3_double_integral(above)).norm(), 1e-11);
  EXPECT_LT((so3_left_jacobian_times_vector_derivative(below, a) -
             so3_left_jacobian_times_vector_derivative(above, a)).norm(), 1e-10);
  EXPECT_LT((so3_double_integral_times_vector_derivative(below, a) -
             so3_double_integral_times_vector_derivative(above, a)).norm(), 1e-10);
}

TEST(RotationIntegrals, DerivativesMatchNumericDifferentiation) {
  const Eigen::Vector3d a(0.7, -9.3, 2.1);
  for (const Eigen::Vector3d& phi : kAngles) {
    const Eigen::Matrix3d dJl = numeric_derivative(
        [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return so3_left_jacobian(x) * a; }, phi);
    const Eigen::Matrix3d dH = numeric_derivative(
        [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return so3_double_integral(x) * a; },
        phi);
    EXPECT_LT((so3_left_jacobian_times_vector_derivative(phi, a) - dJl).norm(), 1e-8)
        << phi.transpose();
    EXPECT_LT((so3_double_integral_times_vector_derivative(phi, a) - dH).norm(), 1e-8)
        << phi.transpose();
  }
}

TEST(RotationIntegrals, SmallAngleLimits) {
  const Eigen::Vector3d a(1.0, 2.0, 3.0);
  EXPECT_LT((so3_double_integral(Eigen::Vector3d::Zero()) - 0.5 * Eigen::Matrix3d::Identity())
                .norm(),
            1e-15);
  // d(Jl(phi) a)/dphi at 0 is -[a]x / 2, d(H(phi) a)/dphi is -[a]x / 6.
  EXPECT_LT((so3_left_jacobian_times_vector_derivative(Eigen::Vector3d::Zero(), a) +
             0.5 * skew(a))
                .norm(),
            1e-15);
  EXPECT_LT((so3_double_integral_times_vector_derivative(Eigen::Vector3d::Zero(), a) +
             skew(a) / 6.0)
                .norm(),
            1e-15);
}

}  // namespace
}  // namespace geoflow
