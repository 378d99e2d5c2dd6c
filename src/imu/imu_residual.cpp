#include "imu/imu_residual.h"

#include "geometry/so3.h"

namespace geoflow {

Eigen::Matrix<double, 15, 30> ImuResidualJacobians::stacked() const {
  Eigen::Matrix<double, 15, 30> J;
  J << pose_i, velocity_i, gyro_bias_i, accel_bias_i, pose_j, velocity_j, gyro_bias_j,
      accel_bias_j;
  return J;
}

ImuResidual imu_residual(const PreintegratedImu& preintegration, const ImuState& state_i,
                         const ImuState& state_j, const Eigen::Vector3d& g_w,
                         ImuResidualJacobians* jacobians) {
  const double dt = preintegration.dt();
  const Eigen::Matrix3d R_i = state_i.T_w_b.rotation();
  const Eigen::Matrix3d R_j = state_j.T_w_b.rotation();
  const Eigen::Vector3d& p_i = state_i.T_w_b.translation();
  const Eigen::Vector3d& p_j = state_j.T_w_b.translation();
  const Eigen::Vector3d& v_i = state_i.v_w;
  const Eigen::Vector3d& v_j = state_j.v_w;

  const Eigen::Vector3d dbg = state_i.bias.b_g - preintegration.linearization_bias().b_g;
  const Eigen::Vector3d phi_bias = preintegration.dR_dbg() * dbg;
  const Eigen::Matrix3d dR = preintegration.delta_R() * so3_exp(phi_bias);
  const Eigen::Vector3d dv = preintegration.corrected_delta_v(state_i.bias);
  const Eigen::Vector3d dp = preintegration.corrected_delta_p(state_i.bias);

  const Eigen::Matrix3d E = dR.transpose() * R_i.transpose() * R_j;  // Exp(r_R)
  const Eigen::Vector3d v_rel = v_j - v_i - g_w * dt;
  const Eigen::Vector3d p_rel = p_j - p_i - v_i * dt - 0.5 * g_w * dt * dt;

  ImuResidual r;
  r.segment<3>(0) = so3_log(E);
  r.segment<3>(3) = R_i.transpose() * v_rel - dv;
  r.segment<3>(6) = R_i.transpose() * p_rel - dp;
  r.segment<3>(9) = state_j.bias.b_g - state_i.bias.b_g;
  r.segment<3>(12) = state_j.bias.b_a - state_i.bias.b_a;
  if (!jacobians) return r;

  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Jr_inv = so3_right_jacobian_inverse(r.segment<3>(0));
  ImuResidualJacobians& J = *jacobians;
  J.pose_i.setZero();
  J.velocity_i.setZero();
  J.gyro_bias_i.setZero();
  J.accel_bias_i.setZero();
  J.pose_j.setZero();
  J.velocity_j.setZero();
  J.gyro_bias_j.setZero();
  J.accel_bias_j.setZero();

  // Pose i: R_i Exp(phi) enters r_R as Exp(r_R) Exp(-R_j^T R_i phi); p_i + R_i rho.
  J.pose_i.block<3, 3>(0, 3) = -Jr_inv * R_j.transpose() * R_i;
  J.pose_i.block<3, 3>(3, 3) = skew(R_i.transpose() * v_rel);
  J.pose_i.block<3, 3>(6, 0) = -I;
  J.pose_i.block<3, 3>(6, 3) = skew(R_i.transpose() * p_rel);

  J.velocity_i.block<3, 3>(3, 0) = -R_i.transpose();
  J.velocity_i.block<3, 3>(6, 0) = -R_i.transpose() * dt;

  // dR(b) = dR0 Exp(J db): a change d moves it by Exp(Jr(J db) J d) on the right.
  J.gyro_bias_i.block<3, 3>(0, 0) =
      -Jr_inv * E.transpose() * so3_right_jacobian(phi_bias) * preintegration.dR_dbg();
  J.gyro_bias_i.block<3, 3>(3, 0) = -preintegration.dv_dbg();
  J.gyro_bias_i.block<3, 3>(6, 0) = -preintegration.dp_dbg();
  J.gyro_bias_i.block<3, 3>(9, 0) = -I;

  J.accel_bias_i.block<3, 3>(3, 0) = -preintegration.dv_dba();
  J.accel_bias_i.block<3, 3>(6, 0) = -preintegration.dp_dba();
  J.accel_bias_i.block<3, 3>(12, 0) = -I;

  // Pose j: R_j Exp(phi) -> Exp(r_R) Exp(phi); p_j + R_j rho.
  J.pose_j.block<3, 3>(0, 3) = Jr_inv;
  J.pose_j.block<3, 3>(6, 0) = R_i.transpose() * R_j;

  J.velocity_j.block<3, 3>(3, 0) = R_i.transpose();
  J.gyro_bias_j.block<3, 3>(9, 0) = I;
  J.accel_bias_j.block<3, 3>(12, 0) = I;
  return r;
}

}  // namespace geoflow
