// SO(3) on Eigen types: exp/log maps, hat/vee, and the right/left Jacobians with inverses.
// Rotation vectors are axis*angle in radians; perturbations are on the right unless named left.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geoflow {

// Skew-symmetric matrix [v]x so that skew(a) * b == a.cross(b).
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

// Exponential map: rotation vector -> rotation. Exact near zero (Taylor branch).
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi);
Eigen::Quaterniond so3_exp_quat(const Eigen::Vector3d& phi);

// Logarithm: rotation -> rotation vector with norm in [0, pi]. Stable near 0 and near pi.
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);
Eigen::Vector3d so3_log(const Eigen::Quaterniond& q);

// Right Jacobian Jr(phi): exp(phi + d) ~= exp(phi) * exp(Jr(phi) d).
Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi);
// Left Jacobian Jl(phi) = Jr(-phi): exp(phi + d) ~= exp(Jl(phi) d) * exp(phi).
Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d so3_left_jacobian_inverse(const Eigen::Vector3d& phi);

// Projects a near-rotation matrix back onto SO(3) (nearest in Frobenius norm).
Eigen::Matrix3d so3_normalize(const Eigen::Matrix3d& R);

}  // namespace geoflow
