// Ceres parameterisation of a body pose as 7 doubles [tx ty tz qx qy qz qw] with the right
// perturbation of geoflow::SE3 (x ⊞ δ = x * exp(δ), δ = [rho; phi]) shared by every factor.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>

#include "geometry/se3.h"

namespace geoflow {

constexpr int kPoseParamSize = 7;  // ambient: translation then Eigen's quaternion coeffs (x y z w)
constexpr int kPoseTangentSize = 6;

using PoseParams = Eigen::Matrix<double, kPoseParamSize, 1>;

// Reads / writes the 7-double layout. pose_from_params normalises the quaternion, so residuals
// built on it are invariant to the quaternion's scale (Ceres's numeric differentiation moves
// off the unit sphere).
SE3 pose_from_params(const double* params);
void pose_to_params(const SE3& pose, double* params);
PoseParams pose_to_params(const SE3& pose);

// The right-perturbation SE(3) manifold. PlusJacobian and MinusJacobian are the true
// derivatives of Plus and Minus at δ = 0, so the manifold passes Ceres's invariant checks and
// any ambient-space cost function (NumericDiff or AutoDiff) can be used with it too.
class SE3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseParamSize; }
  int TangentSize() const override { return kPoseTangentSize; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// d(y ⊟ x)/dy at y = x as a 6x7 matrix (the manifold's MinusJacobian).
Eigen::Matrix<double, 6, 7> se3_minus_jacobian(const double* x);

// Factors compute Jacobians in the tangent space (d r / d δ). Ceres wants d r / d x in the
// ambient space, and multiplies it by PlusJacobian itself. Because the residual depends on x
// only through the normalised pose, d r / d x = (d r / d δ) * MinusJacobian(x) exactly, so
// Ceres then recovers d r / d δ (MinusJacobian * PlusJacobian = I). Writes a row-major
// rows x 7 block into `ambient`.
template <int Rows>
void lift_pose_jacobian(const Eigen::Matrix<double, Rows, 6>& tangent, const double* x,
                        double* ambient) {
  Eigen::Map<Eigen::Matrix<double, Rows, 7, Eigen::RowMajor>> J(ambient);
  J.noalias() = tangent * se3_minus_jacobian(x);
}

}  // namespace geoflow
