// Analytic Jacobians of every back-end factor against central differences (tangent and
// ambient space), the SE3 manifold's invariants, and residual values with known answers.
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <random>

#include "backend/information.h"
#include "backend/jacobian_check.h"
#include "backend/pose_graph_4dof_factor.h"
#include "backend/prior_factors.h"
#include "backend/relative_pose_factor.h"
#include "backend/reprojection_factor.h"
#include "backend/se3_manifold.h"
#include "backend/test_rigs.h"
#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

std::vector<double> as_vector(const PoseParams& p) { return {p.data(), p.data() + 7}; }
std::vector<double> as_vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Matrix6d random_information(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d A;
  for (int i = 0; i < 36; ++i) A(i) = n(rng);
  return A * A.transpose() + 0.5 * Matrix6d::Identity();
}

TEST(SE3Manifold, InvariantsHold) {
  SE3Manifold manifold;
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const SE3 x = SE3::exp(test::random_tangent(rng, 2.0, 1.0));
    const Vector6d delta = test::random_tangent(rng, 0.3, 0.3);
    const SE3 y = x.boxplus(test::random_tangent(rng, 0.3, 0.3));
    const Eigen::VectorXd xv = pose_to_params(x);
    Eigen::VectorXd yv = pose_to_params(y);
    const Eigen::VectorXd dv = delta;
    using namespace ceres;  // the Ceres matchers are unqualified inside the macro
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, dv, yv, 1e-9);
  }
}

TEST(SE3Manifold, PlusIsRightPerturbation) {
  SE3Manifold manifold;
  std::mt19937_64 rng(2);
  const SE3 x = SE3::exp(test::random_tangent(rng, 1.0, 1.0));
  const Vector6d d = test::random_tangent(rng, 0.5, 0.5);
  PoseParams out;
  const PoseParams xp = pose_to_params(x);
  ASSERT_TRUE(manifold.Plus(xp.data(), d.data(), out.data()));
  const SE3 expected = x * SE3::exp(d);
  const SE3 got = pose_from_params(out.data());
  EXPECT_LT((got.translation() - expected.translation()).norm(), 1e-12);
  EXPECT_LT(got.quaternion().angularDistance(expected.quaternion()), 1e-12);
}

TEST(ReprojectionFactor, JacobiansMatchNumericForEveryCamera) {
  const Rig rig = test::make_mixed_test_rig();
  SE3Manifold se3;
  std::mt19937_64 rng(3);
  for (std::size_t k = 0; k < rig.size(); ++k) {
    for (int trial = 0; trial < 10; ++trial) {
      const SE3 T_w_b = SE3::exp(test::random_tangent(rng, 3.0, 1.0));
      const Eigen::Vector3d P_w = test::random_visible_point(rig, k, T_w_b, rng);
      ReprojectionMeasurement m;
      m.camera = static_cast<int>(k);
      m.uv = Eigen::Vector2d(300.0, 200.0);
      m.sigma_px = pixel_sigma(1.0, 1.2, trial % 4);
      m.depth = 2.5;
      m.sigma_depth = 0.03;
      const auto pose = as_vector(pose_to_params(T_w_b));
      const auto point = as_vector(P_w);

      ReprojectionFactor f(rig, m);
      auto e = test::check_jacobians(f, {pose, point}, {&se3, nullptr});
      EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "camera " << k;
      EXPECT_LT(e.ambient, 1e-5 * (1.0 + e.scale)) << "camera " << k;

      ReprojectionDepthFactor fd(rig, m);
      e = test::check_jacobians(fd, {pose, point}, {&se3, nullptr});
      EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "camera " << k;
      EXPECT_LT(e.ambient, 1e-5 * (1.0 + e.scale)) << "camera " << k;

      FixedPointReprojectionFactor ff(rig, m, P_w);
      e = test::check_jacobians(ff, {pose}, {&se3});
      EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "camera " << k;

      FixedPointReprojectionDepthFactor ffd(rig, m, P_w);
      e = test::check_jacobians(ffd, {pose}, {&se3});
      EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "camera " << k;
    }
  }
}

TEST(ReprojectionFactor, JacobiansMatchNumericBeyondNinetyDegreesOfAFisheye) {
  // Camera 1 is a Kannala-Brandt fisheye: points up to ~95 deg off its axis (behind its image
  // plane, z_c < 0) still project.
  const Rig rig = test::make_mixed_test_rig();
  SE3Manifold se3;
  std::mt19937_64 rng(18);
  int checked = 0;
  for (int trial = 0; trial < 200 && checked < 20; ++trial) {
    const SE3 T_w_b = SE3::exp(test::random_tangent(rng, 2.0, 1.0));
    const double theta =
        (80.0 + 15.0 * std::uniform_real_distribution<double>(0, 1)(rng)) * M_PI / 180.0;
    const double az = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    const Eigen::Vector3d p_c =
        2.5 * Eigen::Vector3d(std::sin(theta) * std::cos(az), std::sin(theta) * std::sin(az),
                              std::cos(theta));
    const Eigen::Vector3d P_w = T_w_b * (rig.T_b_c(1) * p_c);
    if (!inside_field_of_view(rig, 1, T_w_b, P_w, 1e-3)) continue;
    ReprojectionMeasurement m;
    m.camera = 1;
    m.uv = Eigen::Vector2d(320.0, 240.0);
    ReprojectionFactor f(rig, m);
    const auto e = test::check_jacobians(f, {as_vector(pose_to_params(T_w_b)), as_vector(P_w)},
                                         {&se3, nullptr}, 1e-7);
    EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "theta " << theta * 180.0 / M_PI;
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST(ReprojectionFactor, ResidualIsWhitenedPixelAndDepthError) {
  const Rig rig = test::make_mixed_test_rig();
  std::mt19937_64 rng(4);
  const SE3 T_w_b = SE3::exp(test::random_tangent(rng, 1.0, 0.5));
  const Eigen::Vector3d P_w = test::random_visible_point(rig, 1, T_w_b, rng);
  Eigen::Vector2d uv;
  ASSERT_TRUE(rig.project(1, T_w_b, P_w, &uv));
  const Eigen::Vector3d p_c = rig.T_b_c(1).inverse() * (T_w_b.inverse() * P_w);
  ReprojectionMeasurement m;
  m.camera = 1;
  m.uv = uv + Eigen::Vector2d(1.44, -2.88);
  m.sigma_px = pixel_sigma(1.0, 1.2, 2);  // 1.44
  m.depth = p_c.z() + 0.1;
  m.sigma_depth = 0.05;
  EXPECT_NEAR(m.sigma_px, 1.44, 1e-12);
  ReprojectionDepthFactor f(rig, m);
  const PoseParams pose = pose_to_params(T_w_b);
  const double* params[2] = {pose.data(), P_w.data()};
  double r[3];
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 1.0, 1e-9);
  EXPECT_NEAR(r[1], -2.0, 1e-9);
  EXPECT_NEAR(r[2], 2.0, 1e-9);
}

TEST(ReprojectionFactor, PointBehindPinholeGivesConstantPenaltyAndZeroJacobian) {
  const Rig rig = test::make_mixed_test_rig();
  const SE3 T_w_b;
  const Eigen::Vector3d P_w(-3.0, 0.0, 0.0);  // behind the front pinhole camera
  ReprojectionMeasurement m;
  m.camera = 0;
  ReprojectionFactor f(rig, m);
  const PoseParams pose = pose_to_params(T_w_b);
  const double* params[2] = {pose.data(), P_w.data()};
  double r[2];
  double J0[14], J1[6];
  std::fill(J0, J0 + 14, 1.0);
  std::fill(J1, J1 + 6, 1.0);
  double* jac[2] = {J0, J1};
  ASSERT_TRUE(f.Evaluate(params, r, jac));
  EXPECT_EQ(r[0], kInvalidProjectionResidual);
  EXPECT_EQ(r[1], kInvalidProjectionResidual);
  for (double v : J0) EXPECT_EQ(v, 0.0);
  for (double v : J1) EXPECT_EQ(v, 0.0);
  EXPECT_FALSE(inside_field_of_view(rig, 0, T_w_b, P_w, 0.0));
  EXPECT_TRUE(inside_field_of_view(rig, 0, T_w_b, Eigen::Vector3d(3.0, 0.1, 0.2), 0.0));
}

TEST(ReprojectionFactor, DepthVariantRejectsMissingDepth) {
  const Rig rig = test::make_mixed_test_rig();
  ReprojectionMeasurement m;
  m.depth = 0.0;
  EXPECT_THROW(ReprojectionDepthFactor(rig, m), Error);
}

TEST(RelativePoseFactor, JacobiansMatchNumeric) {
  SE3Manifold se3;
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const SE3 T_w_i = SE3::exp(test::random_tangent(rng, 3.0, 1.0));
    const SE3 T_w_j = SE3::exp(test::random_tangent(rng, 3.0, 1.0));
    // A measurement near the true relative pose, so the residual is realistic but not zero.
    const SE3 T_i_j_meas = (T_w_i.inverse() * T_w_j).boxplus(test::random_tangent(rng, 0.2, 0.2));
    RelativePoseFactor f(T_i_j_meas, random_information(rng));
    const auto e = test::check_jacobians(
        f, {as_vector(pose_to_params(T_w_i)), as_vector(pose_to_params(T_w_j))}, {&se3, &se3});
    EXPECT_LT(e.tangent, 1e-6 * (1.0 + e.scale));
    EXPECT_LT(e.ambient, 1e-6 * (1.0 + e.scale));
  }
}

TEST(RelativePoseFactor, ZeroAtTheMeasurement) {
  std::mt19937_64 rng(6);
  const SE3 T_w_i = SE3::exp(test::random_tangent(rng, 3.0, 1.0));
  const SE3 T_i_j = SE3::exp(test::random_tangent(rng, 1.0, 1.0));
  RelativePoseFactor f(T_i_j, Matrix6d::Identity());
  const PoseParams pi = pose_to_params(T_w_i), pj = pose_to_params(T_w_i * T_i_j);
  const double* params[2] = {pi.data(), pj.data()};
  Vector6d r;
  ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
}

TEST(PriorFactors, JacobiansMatchNumeric) {
  SE3Manifold se3;
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    const SE3 T_prior = SE3::exp(test::random_tangent(rng, 2.0, 1.0));
    const SE3 T = T_prior.boxplus(test::random_tangent(rng, 0.3, 0.3));
    PosePriorFactor pose_prior(T_prior, random_information(rng));
    auto e = test::check_jacobians(pose_prior, {as_vector(pose_to_params(T))}, {&se3});
    EXPECT_LT(e.tangent, 1e-6 * (1.0 + e.scale));
    EXPECT_LT(e.ambient, 1e-6 * (1.0 + e.scale));

    VectorPriorFactor<3> v_prior(Eigen::Vector3d(1, 2, 3), 10.0 * Eigen::Matrix3d::Identity());
    e = test::check_jacobians(v_prior, {{0.5, 2.5, 3.0}}, {nullptr});
    EXPECT_LT(e.tangent, 1e-7);

    Matrix9d A = Matrix9d::Random();
    const Matrix9d info = A * A.transpose() + Matrix9d::Identity();
    Vector9d prior = Vector9d::Random();
    VelocityBiasPriorFactor vb(prior, info);
    e = test::check_jacobians(vb, {{0.1, 0.2, 0.3}, {0.01, 0.0, -0.01}, {0.1, -0.1, 0.05}},
                              {nullptr, nullptr, nullptr});
    EXPECT_LT(e.tangent, 1e-7 * (1.0 + e.scale));
  }
}

TEST(PriorFactors, InertialStatePriorJacobiansMatchNumeric) {
  SE3Manifold se3;
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 10; ++trial) {
    const SE3 T_prior = SE3::exp(test::random_tangent(rng, 2.0, 1.0));
    const SE3 T = T_prior.boxplus(test::random_tangent(rng, 0.3, 0.3));
    Eigen::Matrix<double, 15, 15> A = Eigen::Matrix<double, 15, 15>::Random();
    const Eigen::Matrix<double, 15, 15> info =
        A * A.transpose() + Eigen::Matrix<double, 15, 15>::Identity();
    InertialStatePriorFactor f(T_prior, Vector9d::Random(), info);
    const auto e = test::check_jacobians(
        f, {as_vector(pose_to_params(T)), {0.1, 0.2, 0.3}, {0.01, 0.0, -0.01}, {0.1, -0.1, 0.05}},
        {&se3, nullptr, nullptr, nullptr});
    EXPECT_LT(e.tangent, 1e-6 * (1.0 + e.scale));
    EXPECT_LT(e.ambient, 1e-6 * (1.0 + e.scale));
  }
}

TEST(PriorFactors, VelocityBiasPriorCostIsMahalanobis) {
  Matrix9d A = Matrix9d::Random();
  const Matrix9d info = A * A.transpose() + Matrix9d::Identity();
  const Vector9d prior = Vector9d::Random();
  const Vector9d x = Vector9d::Random();
  VelocityBiasPriorFactor f(prior, info);
  const double* params[3] = {x.data(), x.data() + 3, x.data() + 6};
  Vector9d r;
  ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
  EXPECT_NEAR(r.squaredNorm(), (x - prior).dot(info * (x - prior)), 1e-9);
}

TEST(Information, SqrtFromCovarianceWhitens) {
  Matrix6d A = Matrix6d::Random();
  const Matrix6d cov = A * A.transpose() + 0.1 * Matrix6d::Identity();
  const Matrix6d S = sqrt_information_from_covariance<6>(cov);
  EXPECT_LT((S * cov * S.transpose() - Matrix6d::Identity()).norm(), 1e-9);
  Matrix6d bad = Matrix6d::Identity();
  bad(2, 2) = -1.0;
  EXPECT_THROW(sqrt_information<6>(bad), Error);
  bad = Matrix6d::Identity();
  bad(0, 1) = 0.5;  // not symmetric
  EXPECT_THROW(sqrt_information<6>(bad), Error);
}

TEST(PoseGraph4DofFactor, JacobiansMatchNumeric) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R_rp = so3_exp(Eigen::Vector3d(0.2 * u(rng) / 3, 0.2 * u(rng) / 3, 0.0));
    Matrix4d A = Matrix4d::Random();
    PoseGraph4DofFactor f(R_rp, Eigen::Vector3d(u(rng), u(rng), u(rng)), u(rng),
                          A * A.transpose() + Matrix4d::Identity());
    const auto e = test::check_jacobians(
        f, {{u(rng), u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng), u(rng)}},
        {nullptr, nullptr});
    EXPECT_LT(e.tangent, 1e-6 * (1.0 + e.scale));
  }
}

TEST(PoseGraph4DofFactor, ZeroForTheMeasuredRelativePose) {
  std::mt19937_64 rng(9);
  const SE3 T_w_i = SE3::exp(test::random_tangent(rng, 2.0, 0.8));
  const SE3 T_i_j = SE3::exp(test::random_tangent(rng, 1.0, 0.8));
  const SE3 T_w_j = T_w_i * T_i_j;
  std::unique_ptr<PoseGraph4DofFactor> f(
      PoseGraph4DofFactor::from_relative_pose(T_w_i.rotation(), T_i_j, Matrix4d::Identity()));
  const Vector4d xi(T_w_i.translation().x(), T_w_i.translation().y(), T_w_i.translation().z(),
                    yaw_of(T_w_i.rotation()));
  const Vector4d xj(T_w_j.translation().x(), T_w_j.translation().y(), T_w_j.translation().z(),
                    yaw_of(T_w_j.rotation()));
  const double* params[2] = {xi.data(), xj.data()};
  Vector4d r;
  ASSERT_TRUE(f->Evaluate(params, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
}

TEST(PoseGraph4DofFactor, YawHelpers) {
  EXPECT_NEAR(wrap_angle(3.5 * M_PI), -0.5 * M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-M_PI), M_PI, 1e-12);
  const Eigen::Matrix3d Rzyx =
      rotation_about_z(0.7) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(yaw_of(Rzyx), 0.7, 1e-12);
}

}  // namespace
}  // namespace geoflow
