// Closed forms for integrating a constant body rate over one IMU step, with their derivatives.
// They let pre-integration and propagation integrate a step of constant (gyro, accel) exactly.
#pragma once

#include <Eigen/Core>

namespace geoflow {

// Over one step of length dt with constant body rate w and specific force a (phi = w dt):
//   R(dt) = R0 Exp(phi),
//   v(dt) = v0 + R0 Jl(phi) a dt,            Jl(phi) = int_0^1 Exp(s phi) ds   (left Jacobian)
//   p(dt) = p0 + v0 dt + R0 H(phi) a dt^2,   H(phi)  = int_0^1 (1 - s) Exp(s phi) ds
// (gravity terms are added by the caller). The geometry module has Jl; H is IMU-specific.
Eigen::Matrix3d so3_double_integral(const Eigen::Vector3d& phi);

// Jacobians with respect to phi of Jl(phi) * a and of H(phi) * a (a held fixed).
Eigen::Matrix3d so3_left_jacobian_times_vector_derivative(const Eigen::Vector3d& phi,
                                                          const Eigen::Vector3d& a);
Eigen::Matrix3d so3_double_integral_times_vector_derivative(const Eigen::Vector3d& phi,
                                                            const Eigen::Vector3d& a);

}  // namespace geoflow
