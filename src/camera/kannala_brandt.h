// Kannala-Brandt fisheye camera (Kalibr "equidistant", OpenCV fisheye): the angle from the optical
// axis maps to an image radius by an odd polynomial, so it handles fields of view beyond 180 deg.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera_model.h"

namespace geoflow {

// For p_c = (X, Y, Z), r = sqrt(X^2 + Y^2), theta = atan2(r, Z) in [0, pi] (Z may be negative):
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   u = fx theta_d X / r + cx,  v = fy theta_d Y / r + cy  (the limit at r = 0 is the centre).
// Valid region: theta <= max_half_fov(), the smallest of (a) the angle where d theta_d / d theta
// reaches zero (beyond it the polynomial folds back), (b) the largest angle over the image border
// grown by one pixel, (c) the configured limit, if any (e.g. the image circle of a lens).
// project() and unproject() agree on this region.
class KannalaBrandtCamera : public CameraModel {
 public:
  // k = {k1, k2, k3, k4}. max_half_fov (radians): 0 = automatic, otherwise an extra limit in
  // (0, pi - 1e-6]. Throws geoflow::Error on bad values.
  KannalaBrandtCamera(int width, int height, double fx, double fy, double cx, double cy,
                      const std::vector<double>& k, double max_half_fov = 0.0);

  std::string type_name() const override { return "kannala-brandt"; }
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const override;
  double max_half_fov() const override { return max_theta_; }
  std::vector<double> intrinsics() const override { return {fx_, fy_, cx_, cy_}; }
  std::vector<double> distortion() const override { return {k1_, k2_, k3_, k4_}; }
  std::unique_ptr<CameraModel> clone() const override;

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }

  // theta_d(theta), and d theta_d / d theta when asked.
  double theta_d(double theta, double* dtheta_d = nullptr) const;
  // Inverts theta_d on [0, max_half_fov()] by safeguarded Newton (to < 1e-10 px); false outside.
  bool theta_from_theta_d(double theta_d, double* theta) const;

  // Angle where d theta_d / d theta first reaches zero (capped at pi - 1e-6).
  double monotonic_theta() const { return monotonic_theta_; }
  // theta_d(max_half_fov()): radius of the valid region in normalised image units.
  double max_theta_d() const { return max_theta_d_; }

 private:
  bool solve_theta(double theta_d, double theta_limit, double* theta) const;
  double compute_monotonic_theta() const;

  double fx_, fy_, cx_, cy_;
  double k1_ = 0.0, k2_ = 0.0, k3_ = 0.0, k4_ = 0.0;
  double monotonic_theta_;
  double max_theta_;
  double max_theta_d_;
};

}  // namespace geoflow
