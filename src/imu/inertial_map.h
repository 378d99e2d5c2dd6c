// Inertial-only MAP estimation over a window of keyframes with fixed vision poses: scale,
// gravity direction, velocities and one IMU bias (the last step of the VI initialisation).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "imu/preintegration.h"

namespace geoflow {

// Keyframes with vision poses: body rotations, and body positions p_w_b = s * p_vision + offset
// (offset = R_w_c p_c_b: the camera-to-body lever arm, metric). preintegrations[k] is k -> k+1.
struct InertialWindow {
  std::vector<Eigen::Matrix3d> R_w_b;
  std::vector<Eigen::Vector3d> p_vision, offset;
  std::vector<PreintegratedImu> preintegrations;
};

struct InertialMapEstimate {
  double scale = 1.0;
  Eigen::Matrix3d R_w_g = Eigen::Matrix3d::Identity();  // gravity_w = R_w_g (0, 0, -|g|)
  std::vector<Eigen::Vector3d> velocities;
  ImuBias bias;
};

struct InertialMapSettings {
  bool fix_scale = false;
  double gravity_magnitude = kGravityMagnitude;
  ImuBias prior_bias;
  double gyro_bias_prior_sigma = 0.1, accel_bias_prior_sigma = 0.1;
  // Metric position noise of the vision poses: added as 2 sigma^2 I to the r_p covariance of
  // each edge (0 treats the poses as exact).
  double vision_position_sigma = 0.0;
  int max_iterations = 50;
};

struct InertialMapSummary {
  bool usable = false;
  std::string message;
  double initial_cost = 0.0, final_cost = 0.0;
};

// Refines `estimate` in place (Levenberg-Marquardt, one thread, deterministic).
InertialMapSummary solve_inertial_map(const InertialWindow& window,
                                      const InertialMapSettings& settings,
                                      InertialMapEstimate* estimate);

// The whitened [r_R, r_v, r_p] of one pre-integration edge as a Ceres cost with analytic
// Jacobians. Parameter blocks: log(scale) [1], gravity tangent theta [2] (gravity =
// R_w_g0 Exp([theta; 0]) (0, 0, -|g|)), v_i [3], v_j [3], b_g [3], b_a [3].
class InertialEdgeCost final : public ceres::SizedCostFunction<9, 1, 2, 3, 3, 3, 3> {
 public:
  InertialEdgeCost(const PreintegratedImu* preintegration, const Eigen::Matrix3d& R_i,
                   const Eigen::Matrix3d& R_j, const Eigen::Vector3d& p_vision_i,
                   const Eigen::Vector3d& p_vision_j, const Eigen::Vector3d& offset_i,
                   const Eigen::Vector3d& offset_j, const Eigen::Matrix3d& R_w_g0,
                   double gravity_magnitude, double vision_position_sigma = 0.0);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const PreintegratedImu* pre_;
  Eigen::Matrix3d R_i_, R_j_, R_w_g0_;
  Eigen::Vector3d p_vision_i_, p_vision_j_, offset_i_, offset_j_;
  double gravity_magnitude_;
  Eigen::Matrix<double, 9, 9> sqrt_information_;
};

}  // namespace geoflow
