#include "geometry/se3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "geometry/so3.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vector6d random_twist(std::mt19937_64& rng, double angle, double translation_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng));
  axis.normalize();
  Vector6d xi;
  xi.head<3>() = translation_scale * Eigen::Vector3d(n(rng), n(rng), n(rng));
  xi.tail<3>() = angle * axis;
  return xi;
}

std::vector<Vector6d> test_twists() {
  std::mt19937_64 rng(3);
  std::vector<Vector6d> out;
  out.push_back(Vector6d::Zero());
  Vector6d pure_translation = Vector6d::Zero();
  pure_translation.head<3>() << 1.0, -2.0, 0.5;
  out.push_back(pure_translation);
  for (double angle : {1e-12, 1e-8, 1e-5, 1e-4, 1e-3, 9e-3, 1.1e-2, 0.05, 0.099, 0.101, 0.5, 1.5,
                       2.5, kPi - 1e-3}) {
    out.push_back(random_twist(rng, angle, 1.0));
  }
  return out;
}

Eigen::Matrix4d twist_hat(const Vector6d& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.topLeftCorner<3, 3>() = skew(xi.tail<3>());
  X.topRightCorner<3, 1>() = xi.head<3>();
  return X;
}

template <typename F>
Matrix6d numeric_jacobian6(const F& f, double h = 1e-6) {
  Matrix6d J;
  for (int i = 0; i < 6; ++i) {
    Vector6d d = Vector6d::Zero();
    d[i] = h;
    J.col(i) = (f(d) - f(-d)) / (2.0 * h);
  }
  return J;
}

TEST(Se3, ExpMatchesMatrixExponential) {
  for (const auto& xi : test_twists()) {
    const Eigen::Matrix4d expected = twist_hat(xi).exp();
    EXPECT_LT((SE3::exp(xi).matrix() - expected).norm(), 1e-12) << xi.transpose();
  }
}

TEST(Se3, LogInvertsExp) {
  for (const auto& xi : test_twists()) {
    const Vector6d back = SE3::exp(xi).log();
    EXPECT_LT((back - xi).norm(), 1e-11 * std::max(1.0, xi.norm())) << xi.transpose();
  }
}

TEST(Se3, ExpInvertsLog) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 20; ++i) {
    const SE3 T = SE3::exp(random_twist(rng, 3.0 * (i + 0.5) / 20.0, 2.0));
    const SE3 back = SE3::exp(T.log());
    EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-12);
  }
}

TEST(Se3, RightJacobianMatchesNumeric) {
  for (const auto& xi : test_twists()) {
    const SE3 T_inv = SE3::exp(xi).inverse();
    const Matrix6d J_num =
        numeric_jacobian6([&](const Vector6d& d) { return (T_inv * SE3::exp(xi + d)).log(); });
    EXPECT_LT((se3_right_jacobian(xi) - J_num).norm(), 1e-8) << xi.transpose();
  }
}

TEST(Se3, LeftJacobianMatchesNumeric) {
  for (const auto& xi : test_twists()) {
    const SE3 T_inv = SE3::exp(xi).inverse();
    const Matrix6d J_num =
        numeric_jacobian6([&](const Vector6d& d) { return (SE3::exp(xi + d) * T_inv).log(); });
    EXPECT_LT((se3_left_jacobian(xi) - J_num).norm(), 1e-8) << xi.transpose();
  }
}

TEST(Se3, RightJacobianInverseMatchesLogDerivative) {
  for (const auto& xi : test_twists()) {
    const SE3 T = SE3::exp(xi);
    const Matrix6d J_num = numeric_jacobian6([&](const Vector6d& d) { return T.boxplus(d).log(); });
    EXPECT_LT((se3_right_jacobian_inverse(xi) - J_num).norm(), 1e-8) << xi.transpose();
  }
}

TEST(Se3, JacobianTimesInverseIsIdentity) {
  for (const auto& xi : test_twists()) {
    EXPECT_LT((se3_right_jacobian(xi) * se3_right_jacobian_inverse(xi) - Matrix6d::Identity()).norm(), 1e-12)
        << xi.transpose();
    EXPECT_LT((se3_left_jacobian(xi) * se3_left_jacobian_inverse(xi) - Matrix6d::Identity()).norm(), 1e-12)
        << xi.transpose();
  }
}

TEST(Se3, LeftJacobianIsAdjointTimesRight) {
  for (const auto& xi : test_twists()) {
    EXPECT_LT((se3_left_jacobian(xi) - SE3::exp(xi).adjoint() * se3_right_jacobian(xi)).norm(), 1e-12)
        << xi.transpose();
  }
}

// Independent reference: Jl(xi) = integral_0^1 Ad(exp(s xi)) ds (the series sum of
// ad(xi)^k / (k+1)!), by composite 5-point Gauss-Legendre quadrature.
Matrix6d left_jacobian_by_quadrature(const Vector6d& xi) {
  const double nodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                           0.9061798459386640};
  const double weights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                             0.4786286704993665, 0.2369268850561891};
  const int intervals = 16;
  const double h = 1.0 / intervals;
  Matrix6d sum = Matrix6d::Zero();
  for (int i = 0; i < intervals; ++i) {
    for (int k = 0; k < 5; ++k) {
      const double s = h * (i + 0.5 + 0.5 * nodes[k]);
      sum += 0.5 * h * weights[k] * SE3::exp(s * xi).adjoint();
    }
  }
  return sum;
}

TEST(Se3, JacobiansMatchQuadratureReferenceToMachinePrecision) {
  // Catches cancellation in the Q-block coefficients for small angles that the 1e-8
  // numeric-differentiation checks cannot see.
  for (const auto& xi : test_twists()) {
    const Matrix6d Jl = left_jacobian_by_quadrature(xi);
    const double tol = 1e-14 * std::max(1.0, xi.norm());
    EXPECT_LT((se3_left_jacobian(xi) - Jl).norm(), tol) << xi.transpose();
    EXPECT_LT((se3_left_jacobian_inverse(xi) * Jl - Matrix6d::Identity()).norm(), 2.0 * tol)
        << xi.transpose();
  }
}

TEST(Se3, AdjointMovesPerturbationAcross) {
  std::mt19937_64 rng(9);
  for (int i = 0; i < 10; ++i) {
    const SE3 T = SE3::exp(random_twist(rng, 0.3 * i, 3.0));
    const Vector6d xi = random_twist(rng, 0.4, 0.5);
    const SE3 lhs = T * SE3::exp(xi) * T.inverse();
    const SE3 rhs = SE3::exp(T.adjoint() * xi);
    EXPECT_LT((lhs.matrix() - rhs.matrix()).norm(), 1e-12);
  }
}

TEST(Se3, BoxplusBoxminusRoundTrip) {
  std::mt19937_64 rng(13);
  for (int i = 0; i < 10; ++i) {
    const SE3 a = SE3::exp(random_twist(rng, 0.25 * i, 2.0));
    const Vector6d d = random_twist(rng, 0.3, 0.4);
    EXPECT_LT((a.boxminus(a.boxplus(d)) - d).norm(), 1e-12);
    const SE3 b = SE3::exp(random_twist(rng, 1.0, 2.0));
    EXPECT_LT((a.boxplus(a.boxminus(b)).matrix() - b.matrix()).norm(), 1e-12);
  }
}

TEST(Se3, BoxplusIsRightPerturbation) {
  const SE3 a(so3_exp(Eigen::Vector3d(0.1, 0.2, 0.3)), Eigen::Vector3d(1.0, 2.0, 3.0));
  Vector6d d = Vector6d::Zero();
  d[0] = 0.5;  // translation along the body x axis of a
  const SE3 b = a.boxplus(d);
  EXPECT_LT((b.translation() - (a.translation() + a.rotation().col(0) * 0.5)).norm(), 1e-14);
  EXPECT_LT((b.rotation() - a.rotation()).norm(), 1e-15);
}

TEST(Se3, InverseAndComposition) {
  std::mt19937_64 rng(17);
  for (int i = 0; i < 10; ++i) {
    const SE3 a = SE3::exp(random_twist(rng, 0.3 * i, 2.0));
    const SE3 b = SE3::exp(random_twist(rng, 2.0, 1.0));
    const SE3 c = SE3::exp(random_twist(rng, 1.0, 4.0));
    EXPECT_LT(((a * a.inverse()).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-14);
    EXPECT_LT(((a.inverse() * a).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-14);
    EXPECT_LT((a.inverse().matrix() - a.matrix().inverse()).norm(), 1e-12);
    EXPECT_LT(((a * b).matrix() - a.matrix() * b.matrix()).norm(), 1e-12);
    EXPECT_LT((((a * b) * c).matrix() - (a * (b * c)).matrix()).norm(), 1e-12);
    const Eigen::Vector3d p(0.3, -2.0, 5.0);
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-12);
    const Eigen::Vector4d ph = a.matrix() * p.homogeneous();
    EXPECT_LT((a * p - ph.head<3>()).norm(), 1e-12);
  }
}

TEST(Se3, IsometryRoundTrip) {
  const SE3 a(so3_exp(Eigen::Vector3d(-0.4, 0.9, 0.3)), Eigen::Vector3d(1.0, -2.0, 0.5));
  const SE3 b(a.isometry());
  EXPECT_LT((b.matrix() - a.matrix()).norm(), 1e-15);
  EXPECT_LT((a.isometry().matrix() - a.matrix()).norm(), 1e-15);
  EXPECT_TRUE(SE3::identity().matrix().isIdentity(0.0));
}

TEST(Se3, ConstructorNormalizesQuaternion) {
  const Eigen::Quaterniond q(2.0, 0.0, 0.0, 0.0);
  const SE3 a(q, Eigen::Vector3d::Zero());
  EXPECT_NEAR(a.quaternion().norm(), 1.0, 1e-15);
}

}  // namespace
}  // namespace geoflow
