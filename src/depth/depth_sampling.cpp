#include "depth/depth_sampling.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {

float sample_valid_depth(const cv::Mat& depth, const Eigen::Vector2f& uv, const DepthValidity& validity) {
  if (depth.empty() || depth.type() != CV_32FC1) return 0.0f;
  if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) return 0.0f;
  const long u = std::lround(uv.x()), v = std::lround(uv.y());
  if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return 0.0f;
  const float d = depth.at<float>(static_cast<int>(v), static_cast<int>(u));
  if (!std::isfinite(d) || d < validity.min_depth_m || d > validity.max_depth_m) return 0.0f;
  const int r = validity.edge_radius_px;
  for (long y = v - r; y <= v + r; ++y) {
    if (y < 0 || y >= depth.rows) continue;
    const float* row = depth.ptr<float>(static_cast<int>(y));
    for (long x = u - r; x <= u + r; ++x) {
      if (x < 0 || x >= depth.cols) continue;
      if (!std::isfinite(row[x]) || row[x] <= 0.0f) return 0.0f;  // a hole beside it
    }
  }
  const auto at = [&](long x, long y, double* inverse) {
    if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) return false;
    *inverse = 1.0 / static_cast<double>(depth.at<float>(static_cast<int>(y), static_cast<int>(x)));
    return true;
  };
  const double c = 1.0 / static_cast<double>(d);
  const double tolerance = validity.max_relative_step * c;
  constexpr long kDirections[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  for (const auto& dir : kDirections) {
    for (long s = 1; s <= r; ++s) {
      double a = 0.0, b = 0.0;
      if (!at(u - s * dir[0], v - s * dir[1], &a) || !at(u + s * dir[0], v + s * dir[1], &b)) continue;
      if (std::abs(a + b - 2.0 * c) > tolerance) return 0.0f;
    }
  }
  return d;
}

float sample_valid_depth(const cv::Mat& depth, const CameraModel& model, const Eigen::Matrix3d& R_depth_image,
                         const Eigen::Vector2f& uv, const DepthValidity& validity) {
  if (R_depth_image.isIdentity(1e-12)) return sample_valid_depth(depth, uv, validity);
  Eigen::Vector3d f;
  if (!model.unproject(uv.cast<double>(), &f)) return 0.0f;
  const Eigen::Vector3d f_depth = R_depth_image * f;
  Eigen::Vector2d uv_depth;
  if (!(f_depth.z() > 0.0) || !(f.z() > 0.0) || !model.project(f_depth, &uv_depth)) return 0.0f;
  const float d = sample_valid_depth(depth, uv_depth.cast<float>(), validity);
  if (d <= 0.0f) return 0.0f;
  // The same range along both rays: z_image = z_depth * f.z / f_depth.z (|f| = |f_depth|).
  const double z = static_cast<double>(d) * f.z() / f_depth.z();
  return z >= validity.min_depth_m && z <= validity.max_depth_m ? static_cast<float>(z) : 0.0f;
}

Eigen::Matrix3d depth_image_rotation(const Eigen::Matrix3d& R_cur_prev, double dt_s, double dt_depth_s) {
  if (!(dt_s > 0.0) || dt_depth_s == 0.0 || !std::isfinite(dt_depth_s)) return Eigen::Matrix3d::Identity();
  return so3_exp(so3_log(R_cur_prev) * (dt_depth_s / dt_s));
}

}  // namespace geoflow
