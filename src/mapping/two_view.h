// Relative pose of two views of one camera from bearing correspondences (any camera model):
// 8-point RANSAC on the essential matrix, or 2-point translation RANSAC under a known rotation
// (gyroscope), then a joint refinement of rotation and translation direction.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/se3.h"

namespace geoflow {

struct RelativePoseOptions {
  double inlier_threshold_rad = 0.004;  // symmetric epipolar angle (about 2 px at f = 460 px)
  int max_iterations = 400;
  double confidence = 0.999;            // early stop of RANSAC
  int refine_iterations = 10;
  uint64_t seed = 0;
};

struct RelativePose {
  bool success = false;
  SE3 T_c1_c2;                 // p_c1 = R p_c2 + t, |t| = 1
  std::vector<bool> inliers;   // per correspondence
  int num_inliers = 0;
  int num_in_front = 0;        // inliers whose rays meet in front of both views
  double median_error_rad = 0.0;
};

// f1[i] (view 1) and f2[i] (view 2) are bearings of the same point. With R_c1_c2_prior the
// rotation seeds a 2-point RANSAC on the translation direction (robust for planar scenes and
// small motions), otherwise the 8-point algorithm is used. Both end with a Gauss-Newton
// refinement of all 5 degrees of freedom on the inliers. success needs >= 8 correspondences
// and more inliers in front than behind the views. Deterministic for a given seed.
RelativePose relative_pose_from_bearings(const std::vector<Eigen::Vector3d>& f1,
                                         const std::vector<Eigen::Vector3d>& f2,
                                         const RelativePoseOptions& options = RelativePoseOptions(),
                                         const std::optional<Eigen::Matrix3d>& R_c1_c2_prior = std::nullopt);

// Depths (lambda1, lambda2) with lambda1 f1 ~= R lambda2 f2 + t in the least-squares sense;
// nullopt for (nearly) parallel rays.
std::optional<Eigen::Vector2d> two_view_depths(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2,
                                               const SE3& T_c1_c2);

}  // namespace geoflow
