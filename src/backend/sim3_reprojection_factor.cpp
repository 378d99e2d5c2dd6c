#include "backend/sim3_reprojection_factor.h"

#include "backend/sim3_manifold.h"
#include "geometry/so3.h"

namespace geoflow {

Eigen::Vector3d sim3_transfer(const Sim3Transform& S_2_1, const Eigen::Vector3d& P,
                              Sim3Transfer direction) {
  return direction == Sim3Transfer::kForward ? S_2_1.apply(P) : inverse(S_2_1).apply(P);
}

bool Sim3ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                      double** jacobians) const {
  const Sim3Transform S = sim3_from_params(parameters[0]);
  const Eigen::Vector3d X = sim3_transfer(S, P_, direction_);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_X;
  if (!rig_.project(static_cast<std::size_t>(m_.camera), SE3(), X, &uv, nullptr,
                    jacobians ? &J_X : nullptr)) {
    residuals[0] = residuals[1] = kInvalidProjectionResidual;
    if (jacobians && jacobians[0])
      Eigen::Map<Eigen::Matrix<double, 2, 8, Eigen::RowMajor>>(jacobians[0]).setZero();
    return true;
  }
  const double w = 1.0 / m_.sigma_px;
  residuals[0] = w * (m_.uv.x() - uv.x());
  residuals[1] = w * (m_.uv.y() - uv.y());
  if (!jacobians || !jacobians[0]) return true;
  // dX/dδ at δ = 0 for S ⊞ δ = S ∘ D(δ), D(δ)(p) = e^sigma Exp(phi) p + rho:
  //   forward X = s R D(δ)(P) + t:    [s R, -s R [P]x, s R P];
  //   inverse X = D(δ)^-1(S^-1 P):    with Q = S^-1 P, [-I, [Q]x, -Q].
  Eigen::Matrix<double, 3, 7> dX;
  if (direction_ == Sim3Transfer::kForward) {
    const Eigen::Matrix3d sR = S.scale * S.T_target_source.rotation();
    dX << sR, -sR * skew(P_), sR * P_;
  } else {
    dX << -Eigen::Matrix3d::Identity(), skew(X), -X;
  }
  const Eigen::Matrix<double, 2, 7> J = -w * J_X * dX;
  lift_sim3_jacobian<2>(J, parameters[0], jacobians[0]);
  return true;
}

}  // namespace geoflow
