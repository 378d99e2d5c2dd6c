#include "backend/reprojection_factor.h"

#include <algorithm>
#include <cmath>

#include "backend/se3_manifold.h"
#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {

double pixel_sigma(double sigma0, double scale_factor, int octave) {
  return sigma0 * std::pow(scale_factor, octave);
}

bool reprojection_residual(const Rig& rig, const ReprojectionMeasurement& m, bool with_depth,
                           const SE3& T_w_b, const Eigen::Vector3d& P_w, double* residual,
                           Eigen::Matrix<double, 3, 6>* J_pose,
                           Eigen::Matrix<double, 3, 3>* J_point) {
  const std::size_t k = static_cast<std::size_t>(m.camera);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 6> Jp;
  Eigen::Matrix<double, 2, 3> Jx;
  const bool want_jacobians = J_pose != nullptr || J_point != nullptr;
  if (!rig.project(k, T_w_b, P_w, &uv, want_jacobians ? &Jp : nullptr,
                   want_jacobians ? &Jx : nullptr)) {
    return false;
  }
  const double w = 1.0 / m.sigma_px;
  residual[0] = w * (m.uv.x() - uv.x());
  residual[1] = w * (m.uv.y() - uv.y());
  if (J_pose) J_pose->topRows<2>() = -w * Jp;
  if (J_point) J_point->topRows<2>() = -w * Jx;
  if (!with_depth) return true;

  // z_c = e3^T (R_c_b p_b + t_c_b), p_b = T_w_b^-1 P_w; under T_w_b exp(δ) the body point moves
  // by d p_b = -rho + [p_b]x phi.
  const SE3 T_c_b = rig.T_b_c(k).inverse();
  const Eigen::Vector3d p_b = T_w_b.inverse() * P_w;
  const Eigen::Vector3d p_c = T_c_b * p_b;
  const double wd = 1.0 / m.sigma_depth;
  residual[2] = wd * (m.depth - p_c.z());
  const Eigen::RowVector3d r_cb_z = T_c_b.rotation().row(2);
  if (J_pose) {
    J_pose->block<1, 3>(2, 0) = wd * r_cb_z;
    J_pose->block<1, 3>(2, 3) = -wd * r_cb_z * skew(p_b);
  }
  if (J_point) J_point->row(2) = -wd * r_cb_z * T_w_b.rotation().transpose();
  return true;
}

bool inside_field_of_view(const Rig& rig, int camera, const SE3& T_w_b, const Eigen::Vector3d& P_w,
                          double margin_rad) {
  const std::size_t k = static_cast<std::size_t>(camera);
  Eigen::Vector2d uv;
  if (!rig.project(k, T_w_b, P_w, &uv)) return false;
  const Eigen::Vector3d p_c = rig.T_b_c(k).inverse() * (T_w_b.inverse() * P_w);
  const double theta = std::atan2(p_c.head<2>().norm(), p_c.z());
  return theta <= rig.model(k).max_half_fov() - margin_rad;
}

namespace {

template <int Rows>
void fill_invalid(double* residuals, double** jacobians, int num_blocks, const int* block_sizes) {
  for (int i = 0; i < Rows; ++i) residuals[i] = i < 2 ? kInvalidProjectionResidual : 0.0;
  if (!jacobians) return;
  for (int b = 0; b < num_blocks; ++b) {
    if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + Rows * block_sizes[b], 0.0);
  }
}

template <int Rows>
bool evaluate_free_point(const Rig& rig, const ReprojectionMeasurement& m,
                         double const* const* parameters, double* residuals, double** jacobians) {
  const SE3 T_w_b = pose_from_params(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> P_w(parameters[1]);
  const bool j_pose = jacobians && jacobians[0];
  const bool j_point = jacobians && jacobians[1];
  Eigen::Matrix<double, 3, 6> Jp;
  Eigen::Matrix<double, 3, 3> Jx;
  double r[3];
  if (!reprojection_residual(rig, m, Rows == 3, T_w_b, P_w, r, j_pose ? &Jp : nullptr,
                             j_point ? &Jx : nullptr)) {
    constexpr int kSizes[2] = {7, 3};
    fill_invalid<Rows>(residuals, jacobians, 2, kSizes);
    return true;
  }
  for (int i = 0; i < Rows; ++i) residuals[i] = r[i];
  if (j_pose) {
    const Eigen::Matrix<double, Rows, 6> Jt = Jp.topRows<Rows>();
    lift_pose_jacobian<Rows>(Jt, parameters[0], jacobians[0]);
  }
  if (j_point) {
    Eigen::Map<Eigen::Matrix<double, Rows, 3, Eigen::RowMajor>> J1(jacobians[1]);
    J1 = Jx.topRows<Rows>();
  }
  return true;
}

template <int Rows>
bool evaluate_fixed_point(const Rig& rig, const ReprojectionMeasurement& m,
                          const Eigen::Vector3d& P_w, double const* const* parameters,
                          double* residuals, double** jacobians) {
  const SE3 T_w_b = pose_from_params(parameters[0]);
  const bool j_pose = jacobians && jacobians[0];
  Eigen::Matrix<double, 3, 6> Jp;
  double r[3];
  if (!reprojection_residual(rig, m, Rows == 3, T_w_b, P_w, r, j_pose ? &Jp : nullptr, nullptr)) {
    constexpr int kSizes[1] = {7};
    fill_invalid<Rows>(residuals, jacobians, 1, kSizes);
    return true;
  }
  for (int i = 0; i < Rows; ++i) residuals[i] = r[i];
  if (j_pose) {
    const Eigen::Matrix<double, Rows, 6> Jt = Jp.topRows<Rows>();
    lift_pose_jacobian<Rows>(Jt, parameters[0], jacobians[0]);
  }
  return true;
}

void require_depth(const ReprojectionMeasurement& m) {
  if (!(m.depth > 0.0) || !(m.sigma_depth > 0.0)) {
    throw Error("depth reprojection factor needs depth > 0 and sigma_depth > 0");
  }
}

}  // namespace

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  return evaluate_free_point<2>(rig_, m_, parameters, residuals, jacobians);
}

ReprojectionDepthFactor::ReprojectionDepthFactor(const Rig& rig, const ReprojectionMeasurement& m)
    : rig_(rig), m_(m) {
  require_depth(m_);
}

bool ReprojectionDepthFactor::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  return evaluate_free_point<3>(rig_, m_, parameters, residuals, jacobians);
}

bool FixedPointReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  return evaluate_fixed_point<2>(rig_, m_, P_w_, parameters, residuals, jacobians);
}

FixedPointReprojectionDepthFactor::FixedPointReprojectionDepthFactor(
    const Rig& rig, const ReprojectionMeasurement& m, const Eigen::Vector3d& P_w)
    : rig_(rig), m_(m), P_w_(P_w) {
  require_depth(m_);
}

bool FixedPointReprojectionDepthFactor::Evaluate(double const* const* parameters, double* residuals,
                                                 double** jacobians) const {
  return evaluate_fixed_point<3>(rig_, m_, P_w_, parameters, residuals, jacobians);
}

}  // namespace geoflow
