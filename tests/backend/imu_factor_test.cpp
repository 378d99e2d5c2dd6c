// The IMU factor: analytic Jacobians (all eight blocks, through the SE3 manifold) against
// central differences, zero residual at consistent states, and Mahalanobis whitening.
#include "backend/imu_factor.h"

#include <gtest/gtest.h>

#include <random>

#include "backend/jacobian_check.h"
#include "backend/se3_manifold.h"
#include "backend/test_rigs.h"
#include "common/error.h"
#include "imu/imu_types.h"

namespace geoflow {
namespace {

PreintegratedImu random_preintegration(std::mt19937_64& rng, const ImuBias& bias, int steps) {
  std::normal_distribution<double> n(0.0, 1.0);
  PreintegratedImu pre(bias, ImuNoise{});
  const Eigen::Vector3d w0(0.3 * n(rng), 0.3 * n(rng), 0.3 * n(rng));
  const Eigen::Vector3d a0(n(rng), n(rng), kGravityMagnitude + n(rng));
  for (int k = 0; k < steps; ++k) {
    const double s = 0.05 * k;
    pre.integrate(0.005, w0 + Eigen::Vector3d(std::sin(s), 0.2 * std::cos(s), 0.1) * 0.2,
                  a0 + Eigen::Vector3d(0.5 * std::cos(s), std::sin(2 * s), 0.3));
  }
  return pre;
}

std::vector<double> vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> vec(const PoseParams& p) { return {p.data(), p.data() + 7}; }

TEST(ImuFactor, JacobiansMatchNumeric) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  SE3Manifold se3;
  const Eigen::Vector3d g(0, 0, -kGravityMagnitude);
  for (int trial = 0; trial < 10; ++trial) {
    ImuBias lin;
    lin.b_g = 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    lin.b_a = 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    const PreintegratedImu pre = random_preintegration(rng, lin, 40);
    ImuState si;
    si.T_w_b = SE3::exp(test::random_tangent(rng, 2.0, 1.0));
    si.v_w = Eigen::Vector3d(n(rng), n(rng), n(rng));
    si.bias.b_g = lin.b_g + 0.003 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    si.bias.b_a = lin.b_a + 0.02 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    // State j near the prediction, so the residual is small but non-zero.
    const NavState pj = pre.predict(si.T_w_b, si.v_w, si.bias, g);
    ImuState sj;
    sj.T_w_b = pj.T_w_b.boxplus(test::random_tangent(rng, 0.05, 0.02));
    sj.v_w = pj.v_w + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    sj.bias.b_g = si.bias.b_g + 1e-3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    sj.bias.b_a = si.bias.b_a + 1e-2 * Eigen::Vector3d(n(rng), n(rng), n(rng));

    ImuFactor f(pre, g);
    const auto e = test::check_jacobians(
        f,
        {vec(pose_to_params(si.T_w_b)), vec(si.v_w), vec(si.bias.b_g), vec(si.bias.b_a),
         vec(pose_to_params(sj.T_w_b)), vec(sj.v_w), vec(sj.bias.b_g), vec(sj.bias.b_a)},
        {&se3, nullptr, nullptr, nullptr, &se3, nullptr, nullptr, nullptr}, 1e-7);
    // The whitened Jacobians are large (sqrt-information of a 0.2 s interval ~1e3..1e5), so
    // compare relative to the largest entry.
    EXPECT_LT(e.tangent, 1e-6 * e.scale) << "trial " << trial;
    EXPECT_LT(e.ambient, 1e-6 * e.scale) << "trial " << trial;
  }
}

TEST(ImuFactor, ZeroAtThePredictionAndMahalanobisCost) {
  std::mt19937_64 rng(12);
  const Eigen::Vector3d g(0, 0, -kGravityMagnitude);
  ImuBias lin;
  lin.b_g = Eigen::Vector3d(0.01, -0.02, 0.005);
  const PreintegratedImu pre = random_preintegration(rng, lin, 40);
  ImuState si;
  si.T_w_b = SE3::exp(test::random_tangent(rng, 2.0, 1.0));
  si.v_w = Eigen::Vector3d(0.3, -0.2, 0.1);
  si.bias = lin;
  const NavState pj = pre.predict(si.T_w_b, si.v_w, si.bias, g);
  ImuState sj;
  sj.T_w_b = pj.T_w_b;
  sj.v_w = pj.v_w;
  sj.bias = lin;
  ImuFactor f(pre, g);
  auto evaluate = [&](const ImuState& a, const ImuState& b) {
    const PoseParams pa = pose_to_params(a.T_w_b), pb = pose_to_params(b.T_w_b);
    const double* params[8] = {pa.data(), a.v_w.data(), a.bias.b_g.data(), a.bias.b_a.data(),
                               pb.data(), b.v_w.data(), b.bias.b_g.data(), b.bias.b_a.data()};
    Eigen::Matrix<double, 15, 1> r;
    EXPECT_TRUE(f.Evaluate(params, r.data(), nullptr));
    return r;
  };
  EXPECT_LT(evaluate(si, sj).norm(), 1e-6);

  ImuState sj2 = sj;
  sj2.v_w += Eigen::Vector3d(0.01, 0.0, -0.02);
  const Eigen::Matrix<double, 15, 1> r = evaluate(si, sj2);
  const ImuResidual raw = imu_residual(pre, si, sj2, g);
  EXPECT_NEAR(r.squaredNorm(), raw.dot(pre.information() * raw), 1e-6 * r.squaredNorm());
}

TEST(ImuFactor, RejectsEmptyPreintegration) {
  const PreintegratedImu empty(ImuBias{}, ImuNoise{});
  EXPECT_THROW(ImuFactor(empty, Eigen::Vector3d(0, 0, -9.81)), Error);
}

}  // namespace
}  // namespace geoflow
