#include "geometry/epipolar.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {
namespace {

// Angle between direction a and the plane with normal n; 0 when n vanishes.
double angle_to_plane(const Eigen::Vector3d& a, const Eigen::Vector3d& n) {
  const double nn = n.norm(), an = a.norm();
  if (!(nn > 1e-15 * an) || !(an > 0.0)) return 0.0;
  // atan2(|a.n|, |a x n|) is exact for both small and near-right angles.
  return std::atan2(std::abs(a.dot(n)), a.cross(n).norm());
}

}  // namespace

Eigen::Matrix3d essential_from_pose(const SE3& T_c1_c2) {
  return skew(T_c1_c2.translation()) * T_c1_c2.rotation();
}

double epipolar_angle_error(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2, const SE3& T_c1_c2) {
  const Eigen::Vector3d t = T_c1_c2.translation();
  const Eigen::Vector3d d2 = T_c1_c2.quaternion() * f2.normalized();
  // Normal of the plane spanned by the baseline and f2's ray, in camera 1 (= E f2 for unit f2).
  const Eigen::Vector3d n = t.cross(d2);
  if (!(n.norm() > 1e-12 * t.norm())) return 0.0;
  return angle_to_plane(f1.normalized(), n);
}

double symmetric_epipolar_angle_error(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2,
                                      const SE3& T_c1_c2) {
  return 0.5 * (epipolar_angle_error(f1, f2, T_c1_c2) + epipolar_angle_error(f2, f1, T_c1_c2.inverse()));
}

bool epipolar_consistent(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2, const SE3& T_c1_c2,
                         double max_angle_rad, bool require_in_front) {
  if (symmetric_epipolar_angle_error(f1, f2, T_c1_c2) > max_angle_rad) return false;
  if (!require_in_front) return true;
  // Closest points of the rays a1 f1 (from 0) and t + a2 d2, in camera 1: solve the 2x2 normal
  // equations; both distances must be positive.
  const Eigen::Vector3d u = f1.normalized();
  const Eigen::Vector3d d = T_c1_c2.quaternion() * f2.normalized();
  const Eigen::Vector3d t = T_c1_c2.translation();
  const double b = u.dot(d);
  const double denom = 1.0 - b * b;
  if (!(denom > 1e-12)) return false;  // parallel rays: no finite intersection
  const double a1 = (u.dot(t) - b * d.dot(t)) / denom;
  const double a2 = (b * u.dot(t) - d.dot(t)) / denom;
  return a1 > 0.0 && a2 > 0.0;
}

}  // namespace geoflow
