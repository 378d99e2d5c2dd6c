// Visual-inertial initialisation: from the first keyframes' vision poses and the
// pre-integrations between them, estimate scale, gravity direction, velocities and IMU biases.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/se3.h"
#include "imu/imu_types.h"
#include "imu/preintegration.h"
#include "imu/stationary_detection.h"

namespace geoflow {

// One keyframe as vision sees it: the pose of the camera named by T_b_c in the options (or of
// the body when T_b_c is the identity) in the vision world frame; translations are up to the
// unknown scale for monocular vision, metric for rigs and depth.
struct VisualInertialKeyframe {
  int64_t t_ns = 0;
  SE3 T_w_c;
};

struct VisualInertialInitOptions {
  SE3 T_b_c;                       // extrinsic of the camera whose poses are given (metric)
  bool fix_scale = false;          // true for metric poses: scale stays 1
  double gravity_magnitude = kGravityMagnitude;

  int min_keyframes = 5;
  double min_duration_s = 1.0;     // time spanned by the keyframes
  double max_dt_mismatch_s = 1e-3; // keyframe time differences vs pre-integration dt

  // Failure checks (success = false with a reason, never an exception):
  double max_gyro_bias = 0.5;              // rad/s: larger estimates mean bad rotations
  double min_accel_excitation = 0.1;       // m/s^2: std of the mean accelerations between
                                           //   keyframes (monocular only: scale needs it)
  double max_gravity_magnitude_error = 1.5;  // m/s^2, |g| of the unconstrained linear solve
  double max_scale_relative_std = 0.1;     // scale std / scale of the linear solve
  double max_map_scale_change = 0.5;       // |s_map / s_linear - 1| before it is inconsistent

  // Inertial-only MAP refinement (Ceres): scale, gravity direction, velocities, one bias.
  bool refine_with_map = true;
  ImuBias prior_bias;                      // bias prior mean (e.g. from a stationary start)
  double gyro_bias_prior_sigma = 0.1;      // rad/s
  double accel_bias_prior_sigma = 0.1;     // m/s^2 (weakly observable over a few seconds)
  // Metric noise of the vision positions, modelled in the MAP (added to the r_p covariance).
  // Without it the IMU-only weights treat the poses as exact and the scale error grows ~10x
  // with 2 mm pose noise; results are insensitive to the value between 1 and 5 mm.
  double vision_position_sigma = 0.005;
  int max_map_iterations = 50;
};

struct ImuInitResult {
  bool success = false;
  std::string failure_reason;
  // Metric positions are scale * vision positions (1 when fix_scale).
  double scale = 1.0;
  // Rotation from the gravity-aligned frame g to the vision world w: gravity in w is
  // R_w_g * (0, 0, -|g|). To make the map gravity-aligned and metric apply
  // p_g = R_w_g^T (scale * p_w), R_g_b = R_w_g^T R_w_b, v_g = R_w_g^T v_w.
  Eigen::Matrix3d R_w_g = Eigen::Matrix3d::Identity();
  Eigen::Vector3d gravity_w = Eigen::Vector3d(0.0, 0.0, -kGravityMagnitude);
  // Body velocity of each keyframe in the vision world frame w, metric (m/s).
  std::vector<Eigen::Vector3d> velocities;
  ImuBias bias;                           // one bias for the whole window
  // Diagnostics of the solves.
  double scale_linear = 0.0;              // before the MAP refinement
  double scale_relative_std = 0.0;        // of the linear solve
  double map_cost_initial = 0.0, map_cost_final = 0.0;
};

// The full initialisation: gyro bias (Gauss-Newton on the rotation residuals), then
// velocities + gravity + scale (linear least squares, gravity refined on the sphere of radius
// |g|), then the inertial-only MAP. `preintegrations[k]` covers keyframes k -> k+1 (any
// linearisation bias; they are re-integrated at the estimated bias). Inconsistent sizes or
// times throw geoflow::Error; too little data or excitation and inconsistent estimates give
// success = false with a failure_reason.
ImuInitResult initialize_visual_inertial(const std::vector<VisualInertialKeyframe>& keyframes,
                                         const std::vector<PreintegratedImu>& preintegrations,
                                         const VisualInertialInitOptions& options = {});

// Re-runs the inertial-only MAP over (more) keyframes starting from an earlier result, e.g. a
// few seconds after the first initialisation. The keyframes are in the same vision frame and
// scale as for `previous` (pass scale 1 and R_w_g = I once the map was aligned); previous's
// velocities belong to the first keyframes, later ones are predicted with the IMU from the last
// known one (the first from a finite difference of positions when none is known).
ImuInitResult refine_visual_inertial(const std::vector<VisualInertialKeyframe>& keyframes,
                                     const std::vector<PreintegratedImu>& preintegrations,
                                     const ImuInitResult& previous,
                                     const VisualInertialInitOptions& options = {});

}  // namespace geoflow
