#include "backend/pose_graph_4dof_factor.h"

#include <cmath>

#include "backend/information.h"

namespace geoflow {

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

Eigen::Matrix3d rotation_about_z(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}

double wrap_angle(double angle) {
  double a = std::remainder(angle, 2.0 * M_PI);  // in [-pi, pi]
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

PoseGraph4DofFactor::PoseGraph4DofFactor(const Eigen::Matrix3d& R_i_roll_pitch,
                                         const Eigen::Vector3d& t_i_j, double yaw_i_j,
                                         const Matrix4d& information)
    : R_i_roll_pitch_(R_i_roll_pitch),
      t_i_j_(t_i_j),
      yaw_i_j_(yaw_i_j),
      sqrt_info_(sqrt_information<4>(information)) {}

PoseGraph4DofFactor* PoseGraph4DofFactor::from_relative_pose(const Eigen::Matrix3d& R_w_i,
                                                             const SE3& T_i_j,
                                                             const Matrix4d& information) {
  const double yaw_i = yaw_of(R_w_i);
  const Eigen::Matrix3d R_rp = rotation_about_z(yaw_i).transpose() * R_w_i;
  const double yaw_j = yaw_of(R_w_i * T_i_j.rotation());
  return new PoseGraph4DofFactor(R_rp, T_i_j.translation(), wrap_angle(yaw_j - yaw_i), information);
}

bool PoseGraph4DofFactor::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> t_i(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> t_j(parameters[1]);
  const double yaw_i = parameters[0][3];
  const double yaw_j = parameters[1][3];
  const Eigen::Matrix3d Rz_i = rotation_about_z(yaw_i);
  const Eigen::Matrix3d R_i_T = R_i_roll_pitch_.transpose() * Rz_i.transpose();
  const Eigen::Vector3d dt = t_j - t_i;
  Vector4d r;
  r.head<3>() = R_i_T * dt - t_i_j_;
  r(3) = wrap_angle(yaw_j - yaw_i - yaw_i_j_);
  Eigen::Map<Vector4d> r_out(residuals);
  r_out = sqrt_info_ * r;
  if (!jacobians) return true;
  if (jacobians[0]) {
    // d Rz(yaw)^T / d yaw = [[-s, c, 0], [-c, -s, 0], [0, 0, 0]].
    const double c = std::cos(yaw_i), s = std::sin(yaw_i);
    Eigen::Matrix3d dRzT;
    dRzT << -s, c, 0.0, -c, -s, 0.0, 0.0, 0.0, 0.0;
    Matrix4d J = Matrix4d::Zero();
    J.topLeftCorner<3, 3>() = -R_i_T;
    J.block<3, 1>(0, 3) = R_i_roll_pitch_.transpose() * dRzT * dt;
    J(3, 3) = -1.0;
    Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> J0(jacobians[0]);
    J0 = sqrt_info_ * J;
  }
  if (jacobians[1]) {
    Matrix4d J = Matrix4d::Zero();
    J.topLeftCorner<3, 3>() = R_i_T;
    J(3, 3) = 1.0;
    Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> J1(jacobians[1]);
    J1 = sqrt_info_ * J;
  }
  return true;
}

}  // namespace geoflow
