#include "imu/imu_residual.h"

#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "geometry/so3.h"
#include "imu/analytic_motion.h"

namespace geoflow {
namespace {

using test::seconds_to_ns;

const ImuBias kTrueBias{Eigen::Vector3d(0.012, -0.008, 0.02), Eigen::Vector3d(0.15, -0.1, 0.07)};

// Noise-free 2 kHz pre-integration of [0.3, 0.8] s of the handheld motion, with the true
// states at both ends.
struct ResidualSetup {
  PreintegratedImu pre;
  ImuState state_i, state_j;
};

ResidualSetup make_setup(const ImuBias& lin_bias) {
  const test::AnalyticMotion motion = test::make_handheld_motion();
  const int64_t t0 = seconds_to_ns(0.3), t1 = seconds_to_ns(0.8);
  ResidualSetup s;
  s.pre = PreintegratedImu(lin_bias, ImuNoise{});
  s.pre.add_samples(test::sample_imu(motion, t0, t1, 500'000, kTrueBias.b_g, kTrueBias.b_a),
                    t0, t1);
  const test::MotionState mi = motion.at(0.3), mj = motion.at(0.8);
  s.state_i = {mi.T_w_b, mi.v_w, kTrueBias};
  s.state_j = {mj.T_w_b, mj.v_w, kTrueBias};
  return s;
}

TEST(ImuResidual, ZeroAtTheTrueStates) {
  const ResidualSetup s = make_setup(kTrueBias);
  const ImuResidual r = imu_residual(s.pre, s.state_i, s.state_j, test::gravity_w());
  EXPECT_LT(r.norm(), 1e-6) << r.transpose();
}

TEST(ImuResidual, SmallWhenTheBiasIsCorrectedToFirstOrder) {
  // Linearised at zero bias, evaluated at the true bias: only second-order terms remain.
  const ResidualSetup s = make_setup(ImuBias{});
  const ImuResidual r = imu_residual(s.pre, s.state_i, s.state_j, test::gravity_w());
  EXPECT_LT(r.head<3>().norm(), 1e-5);
  EXPECT_LT(r.segment<6>(3).norm(), 5e-4);
  EXPECT_LT(r.tail<6>().norm(), 1e-15);
  // Without the correction (states at the linearisation bias) the residual is much larger.
  ImuState i0 = s.state_i, j0 = s.state_j;
  i0.bias = j0.bias = ImuBias{};
  EXPECT_GT(imu_residual(s.pre, i0, j0, test::gravity_w()).head<9>().norm(), 0.05);
}

TEST(ImuResidual, RotationResidualSignAndScale) {
  // Rotating state j by a small angle about its body z moves r_R by exactly that angle.
  const ResidualSetup s = make_setup(kTrueBias);
  ImuState j = s.state_j;
  const Eigen::Vector3d delta(0.0, 0.0, 0.01);
  j.T_w_b = j.T_w_b.boxplus((Vector6d() << 0, 0, 0, delta).finished());
  const ImuResidual r = imu_residual(s.pre, s.state_i, j, test::gravity_w());
  EXPECT_LT((r.head<3>() - delta).norm(), 2e-6);
  // Moving p_j by 1 cm along world x changes r_p by R_i^T (0.01, 0, 0).
  ImuState j2 = s.state_j;
  j2.T_w_b.translation() += Eigen::Vector3d(0.01, 0, 0);
  const ImuResidual r2 = imu_residual(s.pre, s.state_i, j2, test::gravity_w());
  EXPECT_LT((r2.segment<3>(6) -
             s.state_i.T_w_b.rotation().transpose() * Eigen::Vector3d(0.01, 0, 0))
                .norm(),
            2e-6);
}

// Central differences of the residual for a perturbation of one block.
Eigen::MatrixXd numeric_block(const std::function<ImuResidual(const Eigen::VectorXd&)>& f,
                              int dim) {
  const double h = 1e-6;
  Eigen::MatrixXd J(15, dim);
  for (int k = 0; k < dim; ++k) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(dim);
    d(k) = h;
    J.col(k) = (f(d) - f(-d)) / (2.0 * h);
  }
  return J;
}

TEST(ImuResidual, AnalyticJacobiansMatchNumericDifferentiation) {
  const ResidualSetup s = make_setup(ImuBias{});
  const Eigen::Vector3d g = test::gravity_w();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto rnd = [&](int n, double sigma) {
    Eigen::VectorXd v(n);
    for (int k = 0; k < n; ++k) v(k) = sigma * n01(rng);
    return v;
  };
  for (int trial = 0; trial < 5; ++trial) {
    // Away from the truth so every term (large r_R, bias offsets from the linearisation bias,
    // different biases at i and j) is exercised.
    ImuState si = s.state_i, sj = s.state_j;
    si.T_w_b = si.T_w_b.boxplus(Vector6d(rnd(6, 0.2)));
    sj.T_w_b = sj.T_w_b.boxplus(Vector6d(rnd(6, 0.2)));
    si.v_w += Eigen::Vector3d(rnd(3, 0.3));
    sj.v_w += Eigen::Vector3d(rnd(3, 0.3));
    si.bias.b_g += Eigen::Vector3d(rnd(3, 0.02));
    si.bias.b_a += Eigen::Vector3d(rnd(3, 0.1));
    sj.bias.b_g += Eigen::Vector3d(rnd(3, 0.02));
    sj.bias.b_a += Eigen::Vector3d(rnd(3, 0.1));

    ImuResidualJacobians J;
    imu_residual(s.pre, si, sj, g, &J);
    using V = const Eigen::VectorXd&;
    const Eigen::MatrixXd num_pose_i = numeric_block(
        [&](V d) { ImuState x = si; x.T_w_b = x.T_w_b.boxplus(Vector6d(d));
                   return imu_residual(s.pre, x, sj, g); }, 6);
    const Eigen::MatrixXd num_pose_j = numeric_block(
        [&](V d) { ImuState x = sj; x.T_w_b = x.T_w_b.boxplus(Vector6d(d));
                   return imu_residual(s.pre, si, x, g); }, 6);
    auto vec_block = [&](bool at_i, int which) {
      return numeric_block([&, at_i, which](V d) {
        ImuState x = at_i ? si : sj;
        Eigen::Vector3d* target = which == 0 ? &x.v_w : which == 1 ? &x.bias.b_g : &x.bias.b_a;
        *target += Eigen::Vector3d(d);
        return at_i ? imu_residual(s.pre, x, sj, g) : imu_residual(s.pre, si, x, g);
      }, 3);
    };
    const double tol = 1e-6;
    EXPECT_LT((J.pose_i - num_pose_i).norm(), tol) << "pose_i\n" << J.pose_i << "\n" << num_pose_i;
    EXPECT_LT((J.pose_j - num_pose_j).norm(), tol) << "pose_j";
    EXPECT_LT((J.velocity_i - vec_block(true, 0)).norm(), tol) << "v_i";
    EXPECT_LT((J.gyro_bias_i - vec_block(true, 1)).norm(), tol) << "bg_i";
    EXPECT_LT((J.accel_bias_i - vec_block(true, 2)).norm(), tol) << "ba_i";
    EXPECT_LT((J.velocity_j - vec_block(false, 0)).norm(), tol) << "v_j";
    EXPECT_LT((J.gyro_bias_j - vec_block(false, 1)).norm(), tol) << "bg_j";
    EXPECT_LT((J.accel_bias_j - vec_block(false, 2)).norm(), tol) << "ba_j";

    const Eigen::Matrix<double, 15, 30> stacked = J.stacked();
    EXPECT_TRUE((stacked.block<15, 6>(0, 0) == J.pose_i));
    EXPECT_TRUE((stacked.block<15, 3>(0, 9) == J.gyro_bias_i));
    EXPECT_TRUE((stacked.block<15, 6>(0, 15) == J.pose_j));
    EXPECT_TRUE((stacked.block<15, 3>(0, 27) == J.accel_bias_j));
  }
}

}  // namespace
}  // namespace geoflow
