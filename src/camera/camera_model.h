// The camera model interface: projection of camera-frame points to pixels (with Jacobians),
// back-projection of pixels to unit bearings, and the validity rules shared by every model.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace geoflow {

// Pixel (u, v) has its origin at the centre of the top-left pixel (OpenCV's convention).
class CameraModel {
 public:
  virtual ~CameraModel() = default;

  // Short model name as written in configs: "pinhole-radtan" or "kannala-brandt".
  virtual std::string type_name() const = 0;

  int width() const { return width_; }
  int height() const { return height_; }

  // Projects p_c (camera frame, z forward). Returns false when the point is at the centre,
  // behind a pinhole camera, or beyond the model's field of view; it does NOT check the image
  // bounds (use in_image). When J is given and the result is true, J = d uv / d p_c.
  virtual bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
                       Eigen::Matrix<double, 2, 3>* J = nullptr) const = 0;

  // Back-projects a pixel to a unit-norm bearing in the camera frame. Returns false when the
  // pixel is outside the region the model can invert (e.g. beyond the fisheye's image circle).
  virtual bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const = 0;

  // Half of the largest angle from the optical axis that the model projects, in radians.
  virtual double max_half_fov() const = 0;

  // intrinsics() is fx fy cx cy; distortion() the model's coefficients in config order, so
  // make_camera_model(type_name(), width(), height(), intrinsics(), distortion()) rebuilds it.
  virtual std::vector<double> intrinsics() const = 0;
  virtual std::vector<double> distortion() const = 0;

  virtual std::unique_ptr<CameraModel> clone() const = 0;

  // Inside the image with a margin of `border` pixels on every side.
  bool in_image(const Eigen::Vector2d& uv, double border = 0.0) const {
    return uv.x() >= border - 0.5 && uv.y() >= border - 0.5 && uv.x() <= width_ - 0.5 - border &&
           uv.y() <= height_ - 0.5 - border;
  }

 protected:
  CameraModel(int width, int height) : width_(width), height_(height) {}

 private:
  int width_;
  int height_;
};

}  // namespace geoflow
