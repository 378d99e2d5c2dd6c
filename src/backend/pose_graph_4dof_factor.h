// The 4-DoF (x, y, z, yaw) pose-graph edge for visual-inertial loop correction: roll and pitch
// are observable from gravity, so only position and yaw are corrected (VINS-Mono's idea).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "geometry/se3.h"

namespace geoflow {

using Vector4d = Eigen::Matrix<double, 4, 1>;
using Matrix4d = Eigen::Matrix<double, 4, 4>;

// Z-Y-X Euler decomposition R = Rz(yaw) Ry(pitch) Rx(roll) used by the 4-DoF graph.
double yaw_of(const Eigen::Matrix3d& R);
Eigen::Matrix3d rotation_about_z(double yaw);
// Wraps an angle into (-pi, pi].
double wrap_angle(double angle);

// Node parameter block: [x, y, z, yaw] (4 doubles). Node i's roll and pitch are constants of
// the edge: R_i = Rz(yaw_i) * R_i_roll_pitch with R_i_roll_pitch = Rz(yaw_i0)^T R_i0.
// Residual S [R_i^T (t_j - t_i) - t_i_j; wrap(yaw_j - yaw_i - yaw_i_j)].
class PoseGraph4DofFactor final : public ceres::SizedCostFunction<4, 4, 4> {
 public:
  PoseGraph4DofFactor(const Eigen::Matrix3d& R_i_roll_pitch, const Eigen::Vector3d& t_i_j,
                      double yaw_i_j, const Matrix4d& information);

  // The edge for a relative pose measurement T_i_j given node i's current rotation (which
  // supplies roll and pitch): t_i_j is rotated into the roll/pitch frame of node i accordingly
  // and yaw_i_j = yaw(R_w_i R_i_j) - yaw(R_w_i).
  static PoseGraph4DofFactor* from_relative_pose(const Eigen::Matrix3d& R_w_i, const SE3& T_i_j,
                                                 const Matrix4d& information);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Matrix3d R_i_roll_pitch_;
  Eigen::Vector3d t_i_j_;
  double yaw_i_j_;
  Matrix4d sqrt_info_;
};

}  // namespace geoflow
