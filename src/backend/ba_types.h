// Plain-struct inputs and outputs of the bundle-adjustment problems (keyframes, points,
// observations, IMU and relative-pose edges, options, report), independent of any map module.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "geometry/se3.h"
#include "imu/imu_types.h"
#include "imu/preintegration.h"

namespace geoflow {

// One keyframe's state. Velocity and biases take part only when an IMU edge touches the
// keyframe. fixed: the whole state is held constant (older covisible keyframes, the gauge).
struct BaKeyframe {
  int64_t t_ns = 0;
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  ImuBias bias;
  bool fixed = false;
};

// A landmark in world coordinates (XYZ, see README.md for why not inverse depth).
struct BaPoint {
  Eigen::Vector3d P_w = Eigen::Vector3d::Zero();
  bool fixed = false;
};

// Landmark `point` seen by camera `camera` of keyframe `keyframe` at pixel uv, detected at
// pyramid level `octave`. depth > 0 is an RGB-D depth along the camera's z axis (metres).
struct BaObservation {
  int keyframe = 0;
  int camera = 0;
  int point = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  int octave = 0;
  double depth = 0.0;
};

// Pre-integrated IMU between keyframes `from` and `to` (normally consecutive in time).
struct BaImuEdge {
  int from = 0;
  int to = 0;
  PreintegratedImu preintegration;
};

// r3: a relative pose T_from_to measured by GICP between keyframes with valid depth, with its
// 6x6 information in the tangent order [rho; phi]. Robustified with a Cauchy kernel.
struct BaRelativePoseEdge {
  int from = 0;
  int to = 0;
  SE3 T_from_to;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
};

struct BaProblem {
  const Rig* rig = nullptr;  // must outlive the call; extrinsics are held fixed
  std::vector<BaKeyframe> keyframes;
  std::vector<BaPoint> points;
  std::vector<BaObservation> observations;
  std::vector<BaImuEdge> imu_edges;
  std::vector<BaRelativePoseEdge> relative_pose_edges;
};

enum class BaLinearSolver { kAuto, kDenseSchur, kSparseSchur };

struct BaOptions {
  // Pixel noise: sigma = sigma0_px * scale_factor^octave (ORB's pyramid).
  double sigma0_px = 1.0;
  double scale_factor = 1.2;
  // RGB-D depth rows: used when use_depth and min_depth <= depth <= max_depth, with
  // sigma_d = depth_sigma_const + depth_sigma_quadratic * depth^2 (structured-light model).
  bool use_depth = true;
  double min_depth = 0.1;
  double max_depth = 8.0;
  double depth_sigma_const = 0.005;
  double depth_sigma_quadratic = 0.003;

  // Outliers: Huber kernels on the reprojection rows, switching to linear at the 95 % chi-square
  // quantiles, and rejection between rounds: after each solve an observation whose whitened
  // squared error exceeds outlier_chi2_* is flagged and left out of the next round. The
  // rejection uses the 99.5 % quantiles: ORB-SLAM's 5.991 for both would discard one good
  // observation in twenty every round (and cap the flags' precision at ~0.7 with 10 % outliers).
  int rounds = 2;
  double huber_chi2_2dof = 5.991;     // 95 %, 2 degrees of freedom
  double huber_chi2_3dof = 7.815;     // 95 %, 3 degrees of freedom (with depth)
  double outlier_chi2_2dof = 10.597;  // 99.5 %, 2 degrees of freedom
  double outlier_chi2_3dof = 12.838;  // 99.5 %, 3 degrees of freedom
  bool robust_last_round = true;
  // Observations closer than this to the camera model's field-of-view limit sit out the next
  // round (without being flagged): a point at a fisheye's rim would flip in and out of the valid
  // region between steps.
  double fov_margin_rad = 1.0 * 3.14159265358979323846 / 180.0;
  // Cauchy scale for the relative-pose (GICP) edges, in whitened units.
  double relative_pose_cauchy_scale = 1.0;

  // Solver, per round: Levenberg-Marquardt, points eliminated first (Schur).
  int max_iterations = 10;
  double max_solver_time_s = 0.2;
  BaLinearSolver linear_solver = BaLinearSolver::kAuto;
  int dense_schur_max_keyframes = 40;  // kAuto: DENSE_SCHUR up to this many keyframes
  int num_threads = 1;
  bool verbose = false;  // Ceres's per-iteration progress and full report on stdout

  Eigen::Vector3d gravity_w = Eigen::Vector3d(0.0, 0.0, -kGravityMagnitude);
};

struct BaReport {
  // One flag per input observation: true when it was rejected (chi-square test after the last
  // solve, or not projectable at all). Observations outside the optimised set stay false.
  std::vector<bool> outlier;
  std::vector<bool> used;  // took part in the optimisation
  int num_used = 0;
  int num_outliers = 0;
  int num_free_keyframes = 0;
  int num_fixed_keyframes = 0;
  int num_free_points = 0;
  int rounds = 0;
  int iterations = 0;
  double initial_cost = 0.0;  // Ceres cost (1/2 sum of robustified squares) of the first round
  double final_cost = 0.0;    // of the last round
  double solve_time_s = 0.0;
  bool converged = false;   // the last round reached a Ceres convergence criterion
  int gauge_keyframe = -1;  // a keyframe whose pose was fixed for the gauge (-1: none needed)
  std::string message;
};

}  // namespace geoflow
