// Ceres parameterisation of a Sim(3) as 8 doubles [tx ty tz qx qy qz qw log(s)] with the
// retraction of sim3_algebra.h (x ⊞ δ, δ = [rho; phi; sigma]): Sim(3) refinement and pose graphs.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>

#include "backend/sim3_algebra.h"

namespace geoflow {

constexpr int kSim3ParamSize = 8;  // translation, Eigen's quaternion coeffs (x y z w), log scale
constexpr int kSim3TangentSize = 7;

using Sim3Params = Eigen::Matrix<double, kSim3ParamSize, 1>;

// Reads / writes the 8-double layout; sim3_from_params normalises the quaternion, so residuals
// built on it depend on the quaternion only through its direction.
Sim3Transform sim3_from_params(const double* params);
void sim3_to_params(const Sim3Transform& S, double* params);
Sim3Params sim3_to_params(const Sim3Transform& S);

// PlusJacobian and MinusJacobian are the true derivatives of Plus and Minus at δ = 0 (the
// manifold passes Ceres's invariant checks), so ambient-space cost functions (AutoDiff) work too.
class Sim3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kSim3ParamSize; }
  int TangentSize() const override { return kSim3TangentSize; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// d(y ⊟ x)/dy at y = x as a 7x8 matrix (the manifold's MinusJacobian).
Eigen::Matrix<double, 7, 8> sim3_minus_jacobian(const double* x);

// As lift_pose_jacobian (se3_manifold.h): a factor's tangent Jacobian d r / d δ times
// MinusJacobian(x) is its exact ambient Jacobian. Writes a row-major rows x 8 block.
template <int Rows>
void lift_sim3_jacobian(const Eigen::Matrix<double, Rows, 7>& tangent, const double* x,
                        double* ambient) {
  Eigen::Map<Eigen::Matrix<double, Rows, 8, Eigen::RowMajor>> J(ambient);
  J.noalias() = tangent * sim3_minus_jacobian(x);
}

}  // namespace geoflow
