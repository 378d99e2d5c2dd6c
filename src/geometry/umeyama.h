// Least-squares alignment of two corresponding 3-D point sets (Umeyama 1991) in SE(3) or Sim(3):
// finds s, R, t minimising sum |target_i - (s R source_i + t)|^2; used by trajectory evaluation.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "geometry/se3.h"

namespace geoflow {

// A similarity transform target <- source: p_target = scale * R * p_source + t, with R and t
// held in T_target_source (scale 1 for an SE(3) alignment).
struct Sim3Transform {
  SE3 T_target_source;
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& p_source) const {
    return scale * (T_target_source.quaternion() * p_source) + T_target_source.translation();
  }
};

struct AlignmentResult {
  Sim3Transform transform;
  double rmse = 0.0;  // root mean square of |target_i - transform(source_i)| after alignment
};

// Aligns source onto target (same size, corresponding by index). estimate_scale = false gives
// the SE(3) (6-DoF) solution, true the Sim(3) (7-DoF) one.
// Throws geoflow::Error when the sizes differ, a value is not finite, there are fewer than 3
// points, or the points are collinear/coincident (the rotation about the line is then
// undetermined). Uses Eigen::umeyama for the solve; the degeneracy checks are ours.
AlignmentResult align_umeyama(const std::vector<Eigen::Vector3d>& source,
                              const std::vector<Eigen::Vector3d>& target, bool estimate_scale);

}  // namespace geoflow
