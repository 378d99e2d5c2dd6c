// The 15-dimensional IMU pre-integration residual between two body states, with analytic
// Jacobians; the back-end's IMU factor and the inertial initialisation are built on it.
#pragma once

#include <Eigen/Core>

#include "geometry/se3.h"
#include "imu/preintegration.h"

namespace geoflow {

// Full inertial state of one keyframe.
struct ImuState {
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  ImuBias bias;
};

using ImuResidual = Eigen::Matrix<double, 15, 1>;

// Jacobians of imu_residual. Every block has the 15 residual rows [r_R, r_v, r_p, r_bg, r_ba]
// (rows 0-2, 3-5, 6-8, 9-11, 12-14). Columns are the local perturbations:
//   pose_i, pose_j : 6 columns [rho; phi] of the right perturbation T.boxplus(delta) =
//                    T * SE3::exp(delta): the rotation becomes R Exp(phi) and the position
//                    p + R rho to first order (rho is expressed in the body frame).
//   velocity_*     : 3 columns, v_w + dv (world frame, additive).
//   gyro_bias_*, accel_bias_* : 3 columns each, additive.
// stacked() puts them side by side: columns 0-5 pose_i, 6-8 v_i, 9-11 b_g_i, 12-14 b_a_i,
// 15-20 pose_j, 21-23 v_j, 24-26 b_g_j, 27-29 b_a_j.
struct ImuResidualJacobians {
  Eigen::Matrix<double, 15, 6> pose_i;
  Eigen::Matrix<double, 15, 3> velocity_i, gyro_bias_i, accel_bias_i;
  Eigen::Matrix<double, 15, 6> pose_j;
  Eigen::Matrix<double, 15, 3> velocity_j, gyro_bias_j, accel_bias_j;

  Eigen::Matrix<double, 15, 30> stacked() const;
};

// Residual of the pre-integrated measurement i -> j for the states i and j (gravity g_w in the
// world frame, e.g. (0, 0, -kGravityMagnitude)), with the pre-integration corrected to first
// order for the bias of state i (see PreintegratedImu::corrected_delta_*):
//   r_R  = Log(dR(b_i)^T R_i^T R_j)
//   r_v  = R_i^T (v_j - v_i - g dt) - dv(b_i)
//   r_p  = R_i^T (p_j - p_i - v_i dt - g dt^2 / 2) - dp(b_i)
//   r_bg = b_g_j - b_g_i,   r_ba = b_a_j - b_a_i
// Weight it with preintegration.sqrt_information() (cost |S r|^2; S maps all 15 rows).
// Jacobians are filled when `jacobians` is not null. The pose columns are tangent-space
// derivatives for the same perturbation as backend/se3_manifold.h (x * exp([rho; phi])), so a
// Ceres factor on 7-double pose blocks lifts them with lift_pose_jacobian<15>.
ImuResidual imu_residual(const PreintegratedImu& preintegration, const ImuState& state_i,
                         const ImuState& state_j, const Eigen::Vector3d& g_w,
                         ImuResidualJacobians* jacobians = nullptr);

}  // namespace geoflow
