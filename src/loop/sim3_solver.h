// Sim(3) between two keyframes from matched map points (ORB-SLAM's Sim3Solver idea): RANSAC over
// Umeyama minimal sets, inliers by reprojection in both keyframes' cameras, Ceres refinement.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "geometry/umeyama.h"

namespace geoflow {

// Keyframe 1's map point P_1 and keyframe 2's map point P_2 are the same scene point, each in
// its keyframe's body frame. Keyframe 1 sees it with camera camera_1 at uv_1 (pyramid level
// octave_1), keyframe 2 with camera_2 at uv_2.
struct Sim3Correspondence {
  Eigen::Vector3d P_1 = Eigen::Vector3d::Zero();
  Eigen::Vector3d P_2 = Eigen::Vector3d::Zero();
  int camera_1 = 0;
  int camera_2 = 0;
  Eigen::Vector2d uv_1 = Eigen::Vector2d::Zero();
  Eigen::Vector2d uv_2 = Eigen::Vector2d::Zero();
  int octave_1 = 0;
  int octave_2 = 0;
};

struct Sim3SolverOptions {
  int max_iterations = 300;  // RANSAC hypotheses at most (fewer once 99.9% sure of the best)
  int min_inliers = 20;      // fewer after refinement: rejected
  // Inlier: both reprojection errors below threshold_px x scale_factor^octave (ORB-SLAM: the
  // 2-DoF chi-square 99% bound, sqrt(9.21) = 3.03 sigma).
  double threshold_px = 3.03;
  double scale_factor = 1.2;
  uint64_t seed = 0;
  bool refine = true;              // Ceres refinement of the reprojection errors on the inliers
  int refine_iterations = 10;      // per round; two rounds, outliers dropped in between
  double max_solver_time_s = 1e9;  // per round; keep uncapped in tests and deterministic runs
};

struct Sim3SolverResult {
  bool success = false;
  Sim3Transform S_2_1;       // P_2 = S_2_1.apply(P_1)
  std::vector<bool> inlier;  // one per correspondence
  int num_inliers = 0;
  int iterations = 0;         // RANSAC hypotheses drawn
  double rms_error_px = 0.0;  // over both directions of the inliers
  std::string message;        // why it failed (empty on success)
};

// Rejects cleanly (success false, a message) with fewer than 3 correspondences, when every
// minimal set is degenerate (collinear or coincident points), or with too few inliers. Throws
// Error for a camera index outside the rig or a non-finite value.
Sim3SolverResult solve_sim3(const Rig& rig, const std::vector<Sim3Correspondence>& correspondences,
                            const Sim3SolverOptions& options = Sim3SolverOptions());

}  // namespace geoflow
