#include "camera/rig.h"

#include <array>
#include <cmath>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {

Rig::Rig(std::vector<RigCamera> cameras) {
  for (RigCamera& camera : cameras) add_camera(std::move(camera));
}

void Rig::add_camera(RigCamera camera) {
  const std::string label = "rig camera " + std::to_string(cameras_.size()) + " '" + camera.name + "'";
  if (!camera.model) throw Error(label + ": camera model is null");
  if (!camera.T_b_c.translation().allFinite() || !camera.T_b_c.quaternion().coeffs().allFinite()) {
    throw Error(label + ": T_b_c is not finite");
  }
  for (const RigCamera& other : cameras_) {
    if (other.name == camera.name) throw Error(label + ": a camera with this name is already in the rig");
  }
  cameras_.push_back(std::move(camera));
}

bool Rig::project(std::size_t k, const SE3& T_w_b, const Eigen::Vector3d& P_w, Eigen::Vector2d* uv,
                  Eigen::Matrix<double, 2, 6>* J_pose, Eigen::Matrix<double, 2, 3>* J_point) const {
  const RigCamera& cam = cameras_.at(k);
  const Eigen::Matrix3d R_w_b = T_w_b.rotation();
  const Eigen::Matrix3d R_b_c = cam.T_b_c.rotation();
  const Eigen::Vector3d p_b = R_w_b.transpose() * (P_w - T_w_b.translation());
  const Eigen::Vector3d p_c = R_b_c.transpose() * (p_b - cam.T_b_c.translation());
  const bool want_jacobian = J_pose || J_point;
  Eigen::Matrix<double, 2, 3> J_cam;
  if (!cam.model->project(p_c, uv, want_jacobian ? &J_cam : nullptr)) return false;
  if (J_pose) {
    // T_w_b exp(delta) moves p_b to exp(-delta) p_b ~= p_b - rho + p_b x phi (first order).
    const Eigen::Matrix<double, 2, 3> J_b = J_cam * R_b_c.transpose();
    J_pose->leftCols<3>() = -J_b;
    J_pose->rightCols<3>() = J_b * skew(p_b);
  }
  if (J_point) *J_point = J_cam * R_b_c.transpose() * R_w_b.transpose();
  return true;
}

bool Rig::bearing_in_body(std::size_t k, const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_b) const {
  const RigCamera& cam = cameras_.at(k);
  Eigen::Vector3d bearing_c;
  if (!cam.model->unproject(uv, &bearing_c)) return false;
  *bearing_b = cam.T_b_c.quaternion() * bearing_c;
  return true;
}

SE3 Rig::T_ci_cj(std::size_t i, std::size_t j) const {
  return cameras_.at(i).T_b_c.inverse() * cameras_.at(j).T_b_c;
}

bool Rig::cameras_overlap(std::size_t i, std::size_t j) const {
  const CameraModel& model_i = model(i);
  const CameraModel& model_j = model(j);
  if (i == j) return true;
  const SE3 T_i_j = T_ci_cj(i, j);
  // A 17x17 grid over camera j's image and depths spread geometrically over 0.5..10 m: enough to
  // find any overlap wider than a few degrees, at ~2600 projections.
  constexpr int kGrid = 16;
  constexpr std::array<double, 7> kDepths = {0.5, 0.8, 1.3, 2.0, 3.5, 6.0, 10.0};
  for (int a = 0; a <= kGrid; ++a) {
    for (int b = 0; b <= kGrid; ++b) {
      const Eigen::Vector2d uv_j(-0.5 + model_j.width() * a / double(kGrid),
                                 -0.5 + model_j.height() * b / double(kGrid));
      Eigen::Vector3d bearing_j;
      if (!model_j.unproject(uv_j, &bearing_j)) continue;
      for (double depth : kDepths) {
        Eigen::Vector2d uv_i;
        if (model_i.project(T_i_j * (depth * bearing_j), &uv_i) && model_i.in_image(uv_i)) return true;
      }
    }
  }
  return false;
}

std::size_t Rig::index_of(const std::string& name) const {
  for (std::size_t k = 0; k < cameras_.size(); ++k) {
    if (cameras_[k].name == name) return k;
  }
  throw Error("rig has no camera named '" + name + "'");
}

}  // namespace geoflow
