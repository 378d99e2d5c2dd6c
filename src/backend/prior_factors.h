// Prior factors: a pose prior on SE(3) (6 rows) and whitened priors on Euclidean blocks
// (velocity, gyro bias, accel bias), alone or jointly with a full 9x9 information.
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "geometry/se3.h"

namespace geoflow {

// r = S log(T_prior^-1 T), S^T S = information. Parameter block: pose (7, SE3Manifold).
class PosePriorFactor final : public ceres::SizedCostFunction<6, 7> {
 public:
  PosePriorFactor(const SE3& T_prior, const Matrix6d& information);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  SE3 T_prior_inverse_;
  Matrix6d sqrt_info_;
};

// r = S (x - x_prior) on one N-vector block (velocity, a bias). S is given already as the
// square root of the information (e.g. identity / sigma).
template <int N>
class VectorPriorFactor final : public ceres::SizedCostFunction<N, N> {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  VectorPriorFactor(const Vector& prior, const Matrix& sqrt_info)
      : prior_(prior), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Vector> x(parameters[0]);
    Eigen::Map<Vector> r_out(residuals);
    r_out = sqrt_info_ * (x - prior_);
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, N, N, Eigen::RowMajor>> J0(jacobians[0]);
      J0 = sqrt_info_;
    }
    return true;
  }

 private:
  Vector prior_;
  Matrix sqrt_info_;
};

using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Vector9d = Eigen::Matrix<double, 9, 1>;

// Joint prior on [v_w; b_g; b_a] with a full information matrix (e.g. the marginal of the
// previous frame's state in motion-only BA). Parameter blocks: velocity (3), b_g (3), b_a (3).
class VelocityBiasPriorFactor final : public ceres::SizedCostFunction<9, 3, 3, 3> {
 public:
  VelocityBiasPriorFactor(const Vector9d& prior, const Matrix9d& information);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Vector9d prior_;
  Matrix9d sqrt_info_;
};

using Matrix15d = Eigen::Matrix<double, 15, 15>;

// Prior on a full inertial state [log(T_prior^-1 T); v - v0; b_g - b_g0; b_a - b_a0] with a
// 15x15 information in that order (the marginal of a previous motion-only BA). Parameter blocks:
// pose (7, SE3Manifold), velocity (3), b_g (3), b_a (3).
class InertialStatePriorFactor final : public ceres::SizedCostFunction<15, 7, 3, 3, 3> {
 public:
  InertialStatePriorFactor(const SE3& T_prior, const Vector9d& v_bg_ba_prior,
                           const Matrix15d& information);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  SE3 T_prior_inverse_;
  Vector9d v_bg_ba_prior_;
  Matrix15d sqrt_info_;
};

}  // namespace geoflow
