#include "camera/kannala_brandt.h"

#include <algorithm>
#include <cmath>

#include "camera/image_border.h"
#include "camera/intrinsics_validation.h"
#include "common/error.h"

namespace geoflow {
namespace {

const char* const kName = "kannala-brandt";
// Straight behind the camera (theta = pi) the direction in the image is undefined.
constexpr double kMaxTheta = M_PI - 1e-6;
// Relative slack on the valid angle so a pixel on the border of the region round-trips.
constexpr double kRegionSlack = 1e-9;
constexpr double kSolveTolerancePx = 1e-10;
constexpr int kMaxNewtonIterations = 100;
// Below this ratio r / |p| the closed forms divide by ~0; their series limits are exact there.
constexpr double kAxisRatio = 1e-8;

}  // namespace

KannalaBrandtCamera::KannalaBrandtCamera(int width, int height, double fx, double fy, double cx,
                                         double cy, const std::vector<double>& k, double max_half_fov)
    : CameraModel(width, height), fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
  validate_pinhole_intrinsics(kName, width, height, fx, fy, cx, cy);
  if (k.size() != 4) {
    throw Error(std::string(kName) + " camera: expected 4 distortion coefficients (k1 k2 k3 k4), got " +
                std::to_string(k.size()));
  }
  validate_coefficients(kName, k, {"k1", "k2", "k3", "k4"});
  validate_max_half_fov(kName, max_half_fov, kMaxTheta);
  k1_ = k[0];
  k2_ = k[1];
  k3_ = k[2];
  k4_ = k[3];

  monotonic_theta_ = compute_monotonic_theta();
  const double monotonic_theta_d = theta_d(monotonic_theta_);
  const double border_theta = max_over_image_border(width, height, 1.0, [&](const Eigen::Vector2d& uv) {
    const double td = std::hypot((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
    double theta = monotonic_theta_;
    if (td < monotonic_theta_d) solve_theta(td, monotonic_theta_, &theta);
    return theta;
  });
  max_theta_ = std::min(monotonic_theta_, border_theta);
  if (max_half_fov > 0.0) max_theta_ = std::min(max_theta_, max_half_fov);
  max_theta_d_ = theta_d(max_theta_);
}

std::unique_ptr<CameraModel> KannalaBrandtCamera::clone() const {
  return std::make_unique<KannalaBrandtCamera>(*this);
}

double KannalaBrandtCamera::theta_d(double theta, double* dtheta_d) const {
  const double t2 = theta * theta;
  if (dtheta_d) *dtheta_d = 1.0 + t2 * (3.0 * k1_ + t2 * (5.0 * k2_ + t2 * (7.0 * k3_ + t2 * 9.0 * k4_)));
  return theta * (1.0 + t2 * (k1_ + t2 * (k2_ + t2 * (k3_ + t2 * k4_))));
}

double KannalaBrandtCamera::compute_monotonic_theta() const {
  constexpr double kStep = 1e-3;
  double good = 0.0;
  for (double theta = kStep; theta <= kMaxTheta; theta += kStep) {
    double slope;
    theta_d(theta, &slope);
    if (!(slope > 0.0)) {
      double bad = theta;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (good + bad);
        theta_d(mid, &slope);
        (slope > 0.0 ? good : bad) = mid;
      }
      return good;
    }
    good = theta;
  }
  double slope;
  theta_d(kMaxTheta, &slope);
  return slope > 0.0 ? kMaxTheta : good;
}

bool KannalaBrandtCamera::solve_theta(double target, double theta_limit, double* theta) const {
  if (!(target >= 0.0)) return false;
  if (target == 0.0) {
    *theta = 0.0;
    return true;
  }
  const double scale = std::max(fx_, fy_);
  // theta_d is increasing on [0, theta_limit], so [lo, hi] always brackets the root; a Newton
  // step that leaves the bracket is replaced by bisection.
  double lo = 0.0, hi = theta_limit;
  if (!(theta_d(hi) >= target - kSolveTolerancePx / scale)) return false;
  double t = std::min(target, hi);
  for (int it = 0; it < kMaxNewtonIterations; ++it) {
    double slope;
    const double f = theta_d(t, &slope) - target;
    if (std::abs(f) * scale < kSolveTolerancePx) {
      *theta = t;
      return true;
    }
    (f > 0.0 ? hi : lo) = t;
    double next = t - f / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == t) break;
    t = next;
  }
  return false;
}

bool KannalaBrandtCamera::theta_from_theta_d(double theta_d_value, double* theta) const {
  return solve_theta(theta_d_value, std::min(kMaxTheta, max_theta_ * (1.0 + kRegionSlack)), theta);
}

bool KannalaBrandtCamera::project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
                                  Eigen::Matrix<double, 2, 3>* J) const {
  if (!p_c.allFinite()) return false;
  const double x = p_c.x(), y = p_c.y(), z = p_c.z();
  const double r2 = x * x + y * y;
  const double r = std::sqrt(r2);
  if (r == 0.0 && !(z > 0.0)) return false;  // the centre, or straight behind
  const double theta = std::atan2(r, z);
  if (!(theta <= max_theta_ * (1.0 + kRegionSlack)) || theta > kMaxTheta) return false;
  double slope;
  const double td = theta_d(theta, &slope);
  const double rho2 = r2 + z * z;
  // s = theta_d / r, and C = (1/r) d s / d r (fixed z), finite on the axis.
  double s, C;
  if (r < kAxisRatio * std::sqrt(rho2)) {
    // Near the axis (z > 0 here): theta = r/z + O(r^3), so s -> 1/z and C -> (2 k1 - 2/3) / z^3.
    s = 1.0 / z;
    C = (2.0 * k1_ - 2.0 / 3.0) / (z * z * z);
  } else {
    s = td / r;
    C = (slope * z * r / rho2 - td) / (r2 * r);
  }
  *uv = Eigen::Vector2d(fx_ * s * x + cx_, fy_ * s * y + cy_);
  if (J) {
    const double dz = -slope / rho2;
    (*J)(0, 0) = fx_ * (s + x * x * C);
    (*J)(0, 1) = fx_ * x * y * C;
    (*J)(0, 2) = fx_ * x * dz;
    (*J)(1, 0) = fy_ * x * y * C;
    (*J)(1, 1) = fy_ * (s + y * y * C);
    (*J)(1, 2) = fy_ * y * dz;
  }
  return true;
}

bool KannalaBrandtCamera::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  const Eigen::Vector2d m((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  if (!m.allFinite()) return false;
  const double td = m.norm();
  double theta;
  if (!theta_from_theta_d(td, &theta)) return false;
  if (td == 0.0) {
    *bearing = Eigen::Vector3d::UnitZ();
    return true;
  }
  const double sin_over_td = std::sin(theta) / td;
  *bearing = Eigen::Vector3d(sin_over_td * m.x(), sin_over_td * m.y(), std::cos(theta));
  return true;
}

}  // namespace geoflow
