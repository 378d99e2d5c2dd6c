// Two-view epipolar geometry on bearing vectors (any camera model, fisheye included): the
// essential matrix of a relative pose and angular epipolar errors used for match checks.
#pragma once

#include <Eigen/Core>

#include "geometry/se3.h"

namespace geoflow {

// E = [t]x R for T_c1_c2 = (R, t), so that f1^T E f2 = 0 for bearings f1 (camera 1) and f2
// (camera 2) of the same point: p_c1 = R p_c2 + t, and f1, R f2, t are coplanar.
Eigen::Matrix3d essential_from_pose(const SE3& T_c1_c2);

// Angle (radians, [0, pi/2]) between f1 and the epipolar plane in camera 1, the plane through
// both camera centres and the ray of f2. 0 when the plane is undefined (zero baseline, or f2
// along the baseline): then no angle is evidence against the match, and the caller must judge
// the baseline itself. Bearings need not be unit length but must be non-zero.
double epipolar_angle_error(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2, const SE3& T_c1_c2);

// Mean of the one-sided errors in both cameras: (angle of f1 to its plane + angle of f2 to the
// plane through the baseline and f1's ray) / 2. Symmetric under swapping the views.
double symmetric_epipolar_angle_error(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2,
                                      const SE3& T_c1_c2);

// Whether the match passes the symmetric angular test (and, when require_in_front, both rays
// meet in front of both cameras, judged by the midpoint of the two rays).
bool epipolar_consistent(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2, const SE3& T_c1_c2,
                         double max_angle_rad, bool require_in_front = false);

}  // namespace geoflow
