// A calibrated rig of N cameras rigidly attached to the body (IMU) frame, and the projection
// operator h_k(T_w_b, P_w) of the paper with its Jacobians w.r.t. the body pose and the point.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera_model.h"
#include "geometry/se3.h"

namespace geoflow {

struct RigCamera {
  std::string name;                           // e.g. "cam0"
  std::shared_ptr<const CameraModel> model;   // intrinsics and distortion
  SE3 T_b_c;                                  // camera -> body (Kalibr's T_cam_imu inverted)
};

class Rig {
 public:
  Rig() = default;
  // Throws geoflow::Error for a null model, a repeated name or a non-finite T_b_c.
  explicit Rig(std::vector<RigCamera> cameras);

  void add_camera(RigCamera camera);
  std::size_t size() const { return cameras_.size(); }
  const RigCamera& camera(std::size_t k) const { return cameras_.at(k); }
  const CameraModel& model(std::size_t k) const { return *cameras_.at(k).model; }
  const SE3& T_b_c(std::size_t k) const { return cameras_.at(k).T_b_c; }
  const std::vector<RigCamera>& cameras() const { return cameras_; }

  // h_k: projects the world point P_w into camera k of the body pose T_w_b.
  // J_pose is d uv / d delta for the right perturbation T_w_b * exp(delta), delta = [rho; phi];
  // J_point is d uv / d P_w. Returns false where the camera model rejects the point.
  bool project(std::size_t k, const SE3& T_w_b, const Eigen::Vector3d& P_w, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 6>* J_pose = nullptr,
               Eigen::Matrix<double, 2, 3>* J_point = nullptr) const;

  // Unit bearing of pixel uv of camera k, expressed in the body frame.
  bool bearing_in_body(std::size_t k, const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_b) const;

  // Pose of camera j in camera i: p_ci = T_ci_cj(i, j) * p_cj (for cross-view epipolar checks).
  SE3 T_ci_cj(std::size_t i, std::size_t j) const;

  // Whether camera j's image shares scene with camera i's: bearings on a grid over camera j's
  // image, at depths 0.5..10 m, land inside camera i's image. True for i == j.
  bool cameras_overlap(std::size_t i, std::size_t j) const;

  // Index of the camera called `name`; throws geoflow::Error when there is none.
  std::size_t index_of(const std::string& name) const;

 private:
  std::vector<RigCamera> cameras_;
};

}  // namespace geoflow
