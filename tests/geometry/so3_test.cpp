#include "geometry/so3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// Rotation vectors that exercise every branch: zero, tiny, the series/closed-form switch
// points, generic, and close to pi.
std::vector<Eigen::Vector3d> test_rotation_vectors() {
  std::mt19937_64 rng(7);
  std::vector<Eigen::Vector3d> out;
  out.push_back(Eigen::Vector3d::Zero());
  for (double angle : {1e-12, 1e-9, 1e-7, 1e-5, 1e-4, 1e-3, 9e-3, 1.1e-2, 0.05, 0.099, 0.101,
                       0.3, 1.0, 2.0, 2.9, kPi - 1e-3, kPi - 1e-6}) {
    out.push_back(angle * random_unit(rng));
  }
  return out;
}

Eigen::Matrix3d angle_axis(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

TEST(So3, SkewIsCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.5), b(-0.7, 0.4, 1.1);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((skew(a) + skew(a).transpose()).norm(), 1e-15);
}

TEST(So3, ExpMatchesAngleAxis) {
  for (const auto& phi : test_rotation_vectors()) {
    const Eigen::Matrix3d R = so3_exp(phi);
    EXPECT_LT((R - angle_axis(phi)).norm(), 1e-14) << phi.transpose();
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(So3, ExpQuaternionAgreesWithMatrix) {
  for (const auto& phi : test_rotation_vectors()) {
    EXPECT_LT((so3_exp_quat(phi).toRotationMatrix() - so3_exp(phi)).norm(), 1e-15);
    EXPECT_NEAR(so3_exp_quat(phi).norm(), 1.0, 1e-15);
  }
}

TEST(So3, SmallAngleExpIsFirstOrderExact) {
  const Eigen::Vector3d phi(1e-10, -2e-10, 3e-10);
  const Eigen::Matrix3d R = so3_exp(phi);
  EXPECT_LT((R - (Eigen::Matrix3d::Identity() + skew(phi))).norm(), 1e-19);
}

TEST(So3, LogInvertsExp) {
  for (const auto& phi : test_rotation_vectors()) {
    const Eigen::Vector3d back_q = so3_log(so3_exp_quat(phi));
    const Eigen::Vector3d back_m = so3_log(so3_exp(phi));
    // Relative precision for tiny angles, absolute elsewhere.
    const double tol = std::max(1e-15, 1e-12 * phi.norm());
    EXPECT_LT((back_q - phi).norm(), tol) << phi.transpose();
    // Near pi the matrix->quaternion step loses precision in the axis (sqrt conditioning).
    const double tol_m = phi.norm() > 3.0 ? 1e-7 : tol * 10.0;
    EXPECT_LT((back_m - phi).norm(), tol_m) << phi.transpose();
  }
}

TEST(So3, LogAtExactlyPiGivesSameRotation) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -2.0).normalized();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(kPi, axis).toRotationMatrix();
  const Eigen::Vector3d phi = so3_log(R);
  EXPECT_NEAR(phi.norm(), kPi, 1e-9);
  EXPECT_LT((so3_exp(phi) - R).norm(), 1e-9);
  // The axis is +-axis: both represent the same rotation at pi.
  EXPECT_NEAR(std::abs(phi.normalized().dot(axis)), 1.0, 1e-9);
}

TEST(So3, LogWrapsAnglesAbovePi) {
  std::mt19937_64 rng(11);
  for (double angle : {kPi + 0.2, 4.0, 2.0 * kPi - 0.1, 2.0 * kPi + 0.5}) {
    const Eigen::Vector3d phi = angle * random_unit(rng);
    const Eigen::Vector3d back = so3_log(so3_exp(phi));
    EXPECT_LE(back.norm(), kPi + 1e-12);
    EXPECT_LT((so3_exp(back) - so3_exp(phi)).norm(), 1e-12);
  }
}

TEST(So3, LogOfNonUnitQuaternionNormalizes) {
  const Eigen::Vector3d phi(0.2, -0.4, 0.1);
  Eigen::Quaterniond q = so3_exp_quat(phi);
  q.coeffs() *= 3.0;
  EXPECT_LT((so3_log(q) - phi).norm(), 1e-14);
  q.coeffs() *= -1.0;  // the other hemisphere is the same rotation
  EXPECT_LT((so3_log(q) - phi).norm(), 1e-14);
}

// Central-difference derivative of a 3-vector function of a 3-vector.
template <typename F>
Eigen::Matrix3d numeric_jacobian(const F& f, double h = 1e-6) {
  Eigen::Matrix3d J;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[i] = h;
    J.col(i) = (f(d) - f(-d)) / (2.0 * h);
  }
  return J;
}

TEST(So3, RightJacobianMatchesNumeric) {
  for (const auto& phi : test_rotation_vectors()) {
    const Eigen::Matrix3d R = so3_exp(phi);
    // exp(phi + d) = exp(phi) exp(Jr d)  =>  Jr = d/dd log(exp(phi)^T exp(phi + d)).
    const Eigen::Matrix3d J_num = numeric_jacobian(
        [&](const Eigen::Vector3d& d) { return so3_log(Eigen::Matrix3d(R.transpose() * so3_exp(phi + d))); });
    EXPECT_LT((so3_right_jacobian(phi) - J_num).norm(), 1e-8) << phi.transpose();
  }
}

TEST(So3, LeftJacobianMatchesNumeric) {
  for (const auto& phi : test_rotation_vectors()) {
    const Eigen::Matrix3d R = so3_exp(phi);
    const Eigen::Matrix3d J_num = numeric_jacobian(
        [&](const Eigen::Vector3d& d) { return so3_log(Eigen::Matrix3d(so3_exp(phi + d) * R.transpose())); });
    EXPECT_LT((so3_left_jacobian(phi) - J_num).norm(), 1e-8) << phi.transpose();
  }
}

TEST(So3, RightJacobianInverseMatchesNumericLogDerivative) {
  // log(exp(phi) exp(d)) ~= phi + Jr^-1(phi) d.
  for (const auto& phi : test_rotation_vectors()) {
    if (phi.norm() > 3.0) continue;  // log is ill-conditioned right at pi
    const Eigen::Matrix3d R = so3_exp(phi);
    const Eigen::Matrix3d J_num = numeric_jacobian(
        [&](const Eigen::Vector3d& d) { return so3_log(Eigen::Matrix3d(R * so3_exp(d))); });
    EXPECT_LT((so3_right_jacobian_inverse(phi) - J_num).norm(), 1e-8) << phi.transpose();
  }
}

TEST(So3, JacobianTimesInverseIsIdentity) {
  for (const auto& phi : test_rotation_vectors()) {
    EXPECT_LT((so3_right_jacobian(phi) * so3_right_jacobian_inverse(phi) - Eigen::Matrix3d::Identity()).norm(),
              1e-13)
        << phi.transpose();
    EXPECT_LT((so3_left_jacobian(phi) * so3_left_jacobian_inverse(phi) - Eigen::Matrix3d::Identity()).norm(),
              1e-13)
        << phi.transpose();
  }
  // Also for angles beyond pi (the inverse exists up to 2 pi).
  const Eigen::Vector3d phi = 5.0 * Eigen::Vector3d(0.6, 0.0, 0.8);
  EXPECT_LT((so3_right_jacobian(phi) * so3_right_jacobian_inverse(phi) - Eigen::Matrix3d::Identity()).norm(),
            1e-12);
}

TEST(So3, JacobianIdentities) {
  for (const auto& phi : test_rotation_vectors()) {
    // Jl = R Jr and Jr(phi) phi = phi.
    EXPECT_LT((so3_left_jacobian(phi) - so3_exp(phi) * so3_right_jacobian(phi)).norm(), 1e-14);
    EXPECT_LT((so3_right_jacobian(phi) * phi - phi).norm(), 1e-15);
    EXPECT_LT((so3_right_jacobian_inverse(phi) * phi - phi).norm(), 1e-14);
  }
}

// Independent reference: Jr(phi) = integral_0^1 exp(-s [phi]x) ds (the series sum of
// (-W)^k / (k+1)!), by composite 5-point Gauss-Legendre quadrature, accurate to ~1e-16.
Eigen::Matrix3d right_jacobian_by_quadrature(const Eigen::Vector3d& phi) {
  const double nodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                           0.9061798459386640};
  const double weights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                             0.4786286704993665, 0.2369268850561891};
  const int intervals = 16;
  const double h = 1.0 / intervals;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int i = 0; i < intervals; ++i) {
    for (int k = 0; k < 5; ++k) {
      const double s = h * (i + 0.5 + 0.5 * nodes[k]);
      sum += 0.5 * h * weights[k] * angle_axis(-s * phi);
    }
  }
  return sum;
}

TEST(So3, JacobiansMatchQuadratureReferenceToMachinePrecision) {
  // Catches precision loss in the closed forms (e.g. 1 - cos t for small t, 1 + cos t near pi)
  // that the 1e-8 numeric-differentiation checks cannot see.
  for (const auto& phi : test_rotation_vectors()) {
    const Eigen::Matrix3d Jr = right_jacobian_by_quadrature(phi);
    EXPECT_LT((so3_right_jacobian(phi) - Jr).norm(), 2e-15) << phi.transpose();
    EXPECT_LT((so3_right_jacobian_inverse(phi) * Jr - Eigen::Matrix3d::Identity()).norm(), 4e-15)
        << phi.transpose();
    EXPECT_LT((so3_left_jacobian(phi) - Jr.transpose()).norm(), 2e-15) << phi.transpose();
  }
}

TEST(So3, NormalizeProjectsOntoRotations) {
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.3, -0.2, 1.1));
  Eigen::Matrix3d noisy = R;
  noisy(0, 1) += 1e-3;
  noisy(2, 0) -= 2e-3;
  const Eigen::Matrix3d N = so3_normalize(noisy);
  EXPECT_LT((N * N.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(N.determinant(), 1.0, 1e-14);
  EXPECT_LT((N - R).norm(), 3e-3);
  EXPECT_LT((so3_normalize(R) - R).norm(), 1e-14);
  // A reflection is pushed to the nearest proper rotation.
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  EXPECT_NEAR(so3_normalize(reflection).determinant(), 1.0, 1e-14);
}

}  // namespace
}  // namespace geoflow
