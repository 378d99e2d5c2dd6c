#include "camera/pinhole_radtan.h"

#include <cmath>
#include <limits>

#include "camera/image_border.h"
#include "camera/intrinsics_validation.h"
#include "common/error.h"

namespace geoflow {
namespace {

const char* const kName = "pinhole-radtan";
// Points closer to the image plane than this (metres along z) are treated as behind the camera.
constexpr double kMinDepth = 1e-9;
// Relative slack on the valid radius so a pixel on the border of the region round-trips.
constexpr double kRegionSlack = 1e-9;
// Undistortion stops when the reprojected pixel is this close to the target.
constexpr double kUndistortTolerancePx = 1e-10;
constexpr int kMaxNewtonIterations = 50;
// Beyond this normalised radius (89.4 deg) we do not look for a fold: no lens is used there.
constexpr double kMaxFoldSearchRadius = 100.0;
// Directions sampled when checking where the distortion map folds (tangential terms make the
// fold radius depend slightly on direction).
constexpr int kFoldDirections = 64;

double determinant(const Eigen::Matrix2d& J) { return J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0); }

}  // namespace

PinholeRadtanCamera::PinholeRadtanCamera(int width, int height, double fx, double fy, double cx,
                                         double cy, const std::vector<double>& distortion,
                                         double max_half_fov)
    : CameraModel(width, height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), distortion_(distortion) {
  validate_pinhole_intrinsics(kName, width, height, fx, fy, cx, cy);
  if (!(distortion.empty() || distortion.size() == 4 || distortion.size() == 5)) {
    throw Error(std::string(kName) +
                " camera: expected 0, 4 (k1 k2 p1 p2) or 5 (k1 k2 p1 p2 k3) distortion coefficients, got " +
                std::to_string(distortion.size()));
  }
  validate_coefficients(kName, distortion, {"k1", "k2", "p1", "p2", "k3"});
  validate_max_half_fov(kName, max_half_fov, 0.5 * M_PI - 1e-6);
  if (distortion.size() >= 4) {
    k1_ = distortion[0];
    k2_ = distortion[1];
    p1_ = distortion[2];
    p2_ = distortion[3];
  }
  if (distortion.size() == 5) k3_ = distortion[4];

  fold_radius_ = compute_fold_radius();
  // The field of view covers every pixel of the image (plus one pixel of margin), but never
  // reaches past the fold, where two radii would give the same pixel.
  const double border_radius = max_over_image_border(width, height, 1.0, [&](const Eigen::Vector2d& uv) {
    const Eigen::Vector2d x_d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
    Eigen::Vector2d x_n;
    return undistort_within(x_d, fold_radius_, &x_n) ? x_n.norm() : fold_radius_;
  });
  max_radius_ = std::min(fold_radius_, border_radius);
  if (max_half_fov > 0.0) max_radius_ = std::min(max_radius_, std::tan(max_half_fov));
  max_half_fov_ = std::atan(max_radius_);
}

std::unique_ptr<CameraModel> PinholeRadtanCamera::clone() const {
  return std::make_unique<PinholeRadtanCamera>(*this);
}

Eigen::Vector2d PinholeRadtanCamera::distort(const Eigen::Vector2d& x_n, Eigen::Matrix2d* J) const {
  const double x = x_n.x(), y = x_n.y();
  const double x2 = x * x, y2 = y * y, xy = x * y;
  const double r2 = x2 + y2;
  const double radial = 1.0 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
  const Eigen::Vector2d x_d(x * radial + 2.0 * p1_ * xy + p2_ * (r2 + 2.0 * x2),
                            y * radial + p1_ * (r2 + 2.0 * y2) + 2.0 * p2_ * xy);
  if (J) {
    // d radial / d r^2.
    const double dradial = k1_ + r2 * (2.0 * k2_ + 3.0 * r2 * k3_);
    (*J)(0, 0) = radial + 2.0 * x2 * dradial + 2.0 * p1_ * y + 6.0 * p2_ * x;
    (*J)(0, 1) = 2.0 * xy * dradial + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*J)(1, 0) = 2.0 * xy * dradial + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*J)(1, 1) = radial + 2.0 * y2 * dradial + 6.0 * p1_ * y + 2.0 * p2_ * x;
  }
  return x_d;
}

double PinholeRadtanCamera::compute_fold_radius() const {
  if (k1_ == 0.0 && k2_ == 0.0 && k3_ == 0.0 && p1_ == 0.0 && p2_ == 0.0) {
    return std::numeric_limits<double>::infinity();
  }
  // The distortion map is one-to-one while its Jacobian determinant stays positive on every
  // circle r from the centre outwards; the first circle where it reaches zero is the fold.
  const auto min_determinant = [&](double r) {
    double m = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kFoldDirections; ++i) {
      const double a = 2.0 * M_PI * i / kFoldDirections;
      Eigen::Matrix2d J;
      distort(Eigen::Vector2d(r * std::cos(a), r * std::sin(a)), &J);
      m = std::min(m, determinant(J));
    }
    return m;
  };
  double good = 0.0;
  for (double r = 1e-3; r <= kMaxFoldSearchRadius; r *= 1.01) {
    if (!(min_determinant(r) > 0.0)) {
      double bad = r;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (good + bad);
        (min_determinant(mid) > 0.0 ? good : bad) = mid;
      }
      return good;
    }
    good = r;
  }
  return kMaxFoldSearchRadius;
}

bool PinholeRadtanCamera::undistort_within(const Eigen::Vector2d& x_d, double radius_limit,
                                           Eigen::Vector2d* x_n) const {
  if (!x_d.allFinite()) return false;
  const auto pixel_error = [&](const Eigen::Vector2d& e) { return std::hypot(fx_ * e.x(), fy_ * e.y()); };
  Eigen::Vector2d x = x_d;
  if (x.norm() > radius_limit) x *= radius_limit / x.norm();
  for (int it = 0; it < kMaxNewtonIterations; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d e = distort(x, &J) - x_d;
    const double err = pixel_error(e);
    if (err < kUndistortTolerancePx) {
      *x_n = x;
      return true;
    }
    const double det = determinant(J);
    if (!(std::abs(det) > 1e-300)) return false;
    const Eigen::Vector2d step = -(Eigen::Matrix2d() << J(1, 1), -J(0, 1), -J(1, 0), J(0, 0)).finished() * e / det;
    // Damped Newton: halve the step until it reduces the error and stays inside the region
    // (Newton near a strong fold can otherwise jump across it).
    bool accepted = false;
    double t = 1.0;
    for (int ls = 0; ls < 40 && !accepted; ++ls, t *= 0.5) {
      const Eigen::Vector2d candidate = x + t * step;
      if (!(candidate.norm() <= radius_limit)) continue;
      if (pixel_error(distort(candidate) - x_d) < err) {
        x = candidate;
        accepted = true;
      }
    }
    if (!accepted) return false;
  }
  return false;
}

bool PinholeRadtanCamera::undistort(const Eigen::Vector2d& x_d, Eigen::Vector2d* x_n) const {
  return undistort_within(x_d, max_radius_ * (1.0 + kRegionSlack), x_n);
}

bool PinholeRadtanCamera::project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
                                  Eigen::Matrix<double, 2, 3>* J) const {
  const double z = p_c.z();
  if (!(z > kMinDepth) || !p_c.allFinite()) return false;
  const double inv_z = 1.0 / z;
  const Eigen::Vector2d x_n(p_c.x() * inv_z, p_c.y() * inv_z);
  const double limit = max_radius_ * (1.0 + kRegionSlack);
  if (!(x_n.squaredNorm() <= limit * limit)) return false;
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d x_d = distort(x_n, J ? &Jd : nullptr);
  *uv = Eigen::Vector2d(fx_ * x_d.x() + cx_, fy_ * x_d.y() + cy_);
  if (J) {
    Eigen::Matrix<double, 2, 3> dxn_dp;
    dxn_dp << inv_z, 0.0, -x_n.x() * inv_z, 0.0, inv_z, -x_n.y() * inv_z;
    const Eigen::Matrix2d F = Eigen::Vector2d(fx_, fy_).asDiagonal();
    *J = F * Jd * dxn_dp;
  }
  return true;
}

bool PinholeRadtanCamera::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  const Eigen::Vector2d x_d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  Eigen::Vector2d x_n;
  if (!undistort(x_d, &x_n)) return false;
  *bearing = Eigen::Vector3d(x_n.x(), x_n.y(), 1.0).normalized();
  return true;
}

}  // namespace geoflow
