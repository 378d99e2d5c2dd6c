// Pinhole camera with OpenCV's radial-tangential ("radtan", plumb-bob) distortion k1 k2 p1 p2 [k3]:
// projection with its analytic Jacobian, and Newton undistortion for back-projection.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera_model.h"

namespace geoflow {

// Distortion of the normalised point (x, y) = (X/Z, Y/Z), r^2 = x^2 + y^2:
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy.
// Valid region: z > 1e-9 m and r <= tan(max_half_fov()), where max_half_fov() is the smallest of
// (a) the angle where the distortion map stops being one-to-one (its Jacobian determinant reaches
// zero; the polynomial "folds back"), (b) the largest angle over the image border grown by one
// pixel, (c) the configured limit, if any. project() and unproject() agree on this region.
class PinholeRadtanCamera : public CameraModel {
 public:
  // distortion: empty (none), {k1, k2, p1, p2} or {k1, k2, p1, p2, k3}. max_half_fov (radians):
  // 0 = automatic, otherwise an extra limit in (0, pi/2). Throws geoflow::Error on bad values.
  PinholeRadtanCamera(int width, int height, double fx, double fy, double cx, double cy,
                      const std::vector<double>& distortion = {}, double max_half_fov = 0.0);

  std::string type_name() const override { return "pinhole-radtan"; }
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const override;
  double max_half_fov() const override { return max_half_fov_; }
  std::vector<double> intrinsics() const override { return {fx_, fy_, cx_, cy_}; }
  // The coefficients exactly as given to the constructor (0, 4 or 5 values).
  std::vector<double> distortion() const override { return distortion_; }
  std::unique_ptr<CameraModel> clone() const override;

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }

  // Applies the distortion to a normalised point; J = d x_d / d x_n when given.
  Eigen::Vector2d distort(const Eigen::Vector2d& x_n, Eigen::Matrix2d* J = nullptr) const;
  // Inverts distort() by damped Newton to < 1e-10 px; false when it does not converge or the
  // result lies outside the valid region.
  bool undistort(const Eigen::Vector2d& x_d, Eigen::Vector2d* x_n) const;

  // Normalised radius where the distortion stops being one-to-one (infinity without distortion;
  // capped at 100, i.e. 89.4 deg, when no fold is found before).
  double fold_radius() const { return fold_radius_; }
  // tan(max_half_fov()): the largest normalised radius project() accepts.
  double max_radius() const { return max_radius_; }

 private:
  bool undistort_within(const Eigen::Vector2d& x_d, double radius_limit, Eigen::Vector2d* x_n) const;
  double compute_fold_radius() const;

  double fx_, fy_, cx_, cy_;
  double k1_ = 0.0, k2_ = 0.0, p1_ = 0.0, p2_ = 0.0, k3_ = 0.0;
  std::vector<double> distortion_;
  double fold_radius_;
  double max_radius_;
  double max_half_fov_;
};

}  // namespace geoflow
