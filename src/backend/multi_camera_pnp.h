// Absolute pose of a multi-camera rig (non-central PnP): GP3P minimal solutions in a seeded
// RANSAC over correspondences pooled from every camera (OpenGV), then nonlinear refinement.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "geometry/se3.h"

namespace geoflow {

// World point P_w seen by camera `camera` along the unit bearing bearing_c (camera frame).
struct PnpCorrespondence {
  int camera = 0;
  Eigen::Vector3d bearing_c = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d P_w = Eigen::Vector3d::Zero();
};

struct MultiCameraPnpOptions {
  // Inlier test: angle between the measured bearing and the direction to the point under the
  // hypothesis (OpenGV scores 1 - cos of it). 0.01 rad ~ 2 px at f = 190 px.
  double max_angle_rad = 0.01;
  int max_iterations = 500;   // RANSAC hypotheses at most
  double probability = 0.99;  // stop once an outlier-free sample was drawn with this probability
  int min_inliers = 10;       // fewer after refinement: failure
  // Nonlinear refinement (OpenGV's optimize_nonlinear on the inliers) with re-selection of the
  // inliers, repeated while the set changes, at most this many times (0 = none).
  int refinement_rounds = 3;
  uint64_t seed = 0;  // RANSAC sampling; the same seed and input give the same result
};

struct MultiCameraPnpResult {
  bool success = false;
  SE3 T_w_b;
  std::vector<bool> inlier;             // per correspondence
  std::vector<int> inliers_per_camera;  // rig.size() entries
  int num_inliers = 0;
  int iterations = 0;    // RANSAC hypotheses drawn
  bool central = false;  // all correspondences in one camera: central P3P (Kneip)
  std::string message;   // why it failed
};

// Solves T_w_b from correspondences of any cameras of the rig (extrinsics T_b_c[k] fixed).
// Correspondences of a single camera use the central solver (P3P, Kneip) on that camera, others
// GP3P; both need at least 4 correspondences (3 for the solutions plus one to pick among them):
// fewer, or no consensus of min_inliers, returns success = false with a message. Throws Error
// for a camera index outside the rig, a non-finite point, or a bearing that is not unit length.
//
// Determinism: OpenGV's sac problems seed their generator from the clock (or a fixed 12345);
// here the problem's public generator is replaced by one built from options.seed before
// sac::Ransac runs, so a seed fully determines the result.
MultiCameraPnpResult solve_multi_camera_pnp(const std::vector<SE3>& T_b_c,
                                            const std::vector<PnpCorrespondence>& correspondences,
                                            const MultiCameraPnpOptions& options = MultiCameraPnpOptions());
MultiCameraPnpResult solve_multi_camera_pnp(const Rig& rig,
                                            const std::vector<PnpCorrespondence>& correspondences,
                                            const MultiCameraPnpOptions& options = MultiCameraPnpOptions());

}  // namespace geoflow
