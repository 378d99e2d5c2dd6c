#include "backend/imu_factor.h"

#include <Eigen/Cholesky>

#include "backend/se3_manifold.h"
#include "common/error.h"

namespace geoflow {

ImuState imu_state_from_params(const double* pose, const double* velocity, const double* b_g,
                               const double* b_a) {
  ImuState s;
  s.T_w_b = pose_from_params(pose);
  s.v_w = Eigen::Map<const Eigen::Vector3d>(velocity);
  s.bias.b_g = Eigen::Map<const Eigen::Vector3d>(b_g);
  s.bias.b_a = Eigen::Map<const Eigen::Vector3d>(b_a);
  return s;
}

ImuFactor::ImuFactor(const PreintegratedImu& preintegration, const Eigen::Vector3d& g_w)
    : preintegration_(preintegration), g_w_(g_w) {
  if (!(preintegration_.dt() > 0.0)) throw Error("IMU factor: empty pre-integration (dt = 0)");
  // information() floors tiny eigenvalues of the covariance, so its LLT exists; fall back to
  // the eigen-decomposition square root should rounding still make it indefinite.
  const Matrix15d information = preintegration_.information();
  const Eigen::LLT<Matrix15d> llt(information);
  sqrt_info_ =
      llt.info() == Eigen::Success ? Matrix15d(llt.matrixU()) : preintegration_.sqrt_information();
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals,
                         double** jacobians) const {
  const ImuState si =
      imu_state_from_params(parameters[0], parameters[1], parameters[2], parameters[3]);
  const ImuState sj =
      imu_state_from_params(parameters[4], parameters[5], parameters[6], parameters[7]);
  const bool any_jacobian = jacobians != nullptr;
  ImuResidualJacobians J;
  const ImuResidual r = imu_residual(preintegration_, si, sj, g_w_, any_jacobian ? &J : nullptr);
  if (!r.allFinite()) return false;
  Eigen::Map<ImuResidual> r_out(residuals);
  r_out = sqrt_info_ * r;
  if (!any_jacobian) return true;

  using Block3 = Eigen::Matrix<double, 15, 3, Eigen::RowMajor>;
  if (jacobians[0]) {
    const Eigen::Matrix<double, 15, 6> Jw = sqrt_info_ * J.pose_i;
    lift_pose_jacobian<15>(Jw, parameters[0], jacobians[0]);
  }
  if (jacobians[4]) {
    const Eigen::Matrix<double, 15, 6> Jw = sqrt_info_ * J.pose_j;
    lift_pose_jacobian<15>(Jw, parameters[4], jacobians[4]);
  }
  const Eigen::Matrix<double, 15, 3>* blocks3[8] = {nullptr,         &J.velocity_i,  &J.gyro_bias_i,
                                                    &J.accel_bias_i, nullptr,        &J.velocity_j,
                                                    &J.gyro_bias_j,  &J.accel_bias_j};
  for (int b = 0; b < 8; ++b) {
    if (blocks3[b] == nullptr || jacobians[b] == nullptr) continue;
    Eigen::Map<Block3> out(jacobians[b]);
    out = sqrt_info_ * (*blocks3[b]);
  }
  return true;
}

}  // namespace geoflow
