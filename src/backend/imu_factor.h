// r1 of the paper: the 15-dimensional IMU pre-integration factor between two keyframe states,
// built on imu_residual's analytic Jacobians and whitened by the pre-integration's information.
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "imu/imu_residual.h"
#include "imu/preintegration.h"

namespace geoflow {

// Parameter blocks (in this order): pose_i (7, SE3Manifold), v_i (3), b_g_i (3), b_a_i (3),
// pose_j (7), v_j (3), b_g_j (3), b_a_j (3). Residual S r with r = imu_residual(...) ordered
// [r_R, r_v, r_p, r_bg, r_ba] and S the upper Cholesky factor of the pre-integration's
// information (LLT of the inverse covariance), so the cost is the Mahalanobis distance.
// The pre-integration is copied (it is small), so the factor owns everything it uses.
class ImuFactor final : public ceres::SizedCostFunction<15, 7, 3, 3, 3, 7, 3, 3, 3> {
 public:
  ImuFactor(const PreintegratedImu& preintegration, const Eigen::Vector3d& g_w);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const PreintegratedImu& preintegration() const { return preintegration_; }
  const Matrix15d& sqrt_information() const { return sqrt_info_; }

 private:
  PreintegratedImu preintegration_;
  Eigen::Vector3d g_w_;
  Matrix15d sqrt_info_;
};

// The state i and j read from the eight parameter blocks in ImuFactor's order.
ImuState imu_state_from_params(const double* pose, const double* velocity, const double* b_g,
                               const double* b_a);

}  // namespace geoflow
