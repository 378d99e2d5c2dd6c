#include "imu/inertial_map.h"

#include <gtest/gtest.h>

#include "geometry/so3.h"
#include "imu/analytic_motion.h"

namespace geoflow {
namespace {

// The analytic Jacobians of the MAP edge (chain rule through scale, gravity tangent and the
// shared bias) against central differences.
TEST(InertialMap, EdgeJacobiansMatchNumericDifferentiation) {
  const test::AnalyticMotion motion = test::make_handheld_motion();
  const ImuSamples samples = test::sample_imu(motion, 0, test::seconds_to_ns(1.0), 5'000'000);
  PreintegratedImu pre(ImuBias{}, ImuNoise{});
  pre.add_samples(samples, 200'000'000, 450'000'000);
  const Eigen::Matrix3d R_i = so3_exp(Eigen::Vector3d(0.1, -0.2, 0.3));
  const Eigen::Matrix3d R_j = so3_exp(Eigen::Vector3d(0.2, -0.1, 0.4));
  const Eigen::Matrix3d R_w_g0 = so3_exp(Eigen::Vector3d(0.3, 0.1, -0.5));
  const InertialEdgeCost cost(&pre, R_i, R_j, Eigen::Vector3d(0.1, 0.2, 0.3),
                              Eigen::Vector3d(0.3, 0.1, 0.2), Eigen::Vector3d(0.01, 0.02, -0.03),
                              Eigen::Vector3d(-0.02, 0.01, 0.02), R_w_g0, kGravityMagnitude);
  std::vector<std::vector<double>> params = {
      {std::log(2.3)}, {0.05, -0.08}, {0.3, -0.2, 0.1}, {0.5, 0.1, -0.3},
      {0.01, -0.02, 0.03}, {0.1, 0.2, -0.1}};
  const int sizes[] = {1, 2, 3, 3, 3, 3};
  auto evaluate = [&](std::vector<std::vector<double>> p, double** jac) {
    std::vector<const double*> ptrs;
    for (auto& b : p) ptrs.push_back(b.data());
    Eigen::Matrix<double, 9, 1> r;
    EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), jac));
    return r;
  };
  std::vector<std::vector<double>> jac_storage(6);
  std::vector<double*> jac_ptrs;
  for (int b = 0; b < 6; ++b) {
    jac_storage[b].resize(9 * sizes[b]);
    jac_ptrs.push_back(jac_storage[b].data());
  }
  evaluate(params, jac_ptrs.data());
  const double h = 1e-6;
  for (int b = 0; b < 6; ++b) {
    for (int k = 0; k < sizes[b]; ++k) {
      auto plus = params, minus = params;
      plus[b][k] += h;
      minus[b][k] -= h;
      const Eigen::Matrix<double, 9, 1> num = (evaluate(plus, nullptr) - evaluate(minus, nullptr)) / (2 * h);
      for (int row = 0; row < 9; ++row) {
        const double analytic = jac_storage[b][row * sizes[b] + k];  // row-major
        EXPECT_NEAR(analytic, num(row), 1e-5 * std::max(1.0, std::abs(num(row))))
            << "block " << b << " column " << k << " row " << row;
      }
    }
  }
}

}  // namespace
}  // namespace geoflow
