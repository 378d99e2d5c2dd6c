// Motion-only bundle adjustment (tracking): one body state against fixed map points seen by
// any camera of the rig, optionally tied by the IMU to the previous frame or keyframe.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "imu/preintegration.h"

namespace geoflow {

// A fixed world point P_w observed by camera `camera` at uv (octave, optional RGB-D depth).
struct MotionOnlyObservation {
  int camera = 0;
  Eigen::Vector3d P_w = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  int octave = 0;
  double depth = 0.0;
};

struct MotionOnlyBaProblem {
  const Rig* rig = nullptr;
  BaKeyframe frame;  // initial guess; its `fixed` flag is ignored
  std::vector<MotionOnlyObservation> observations;

  // Inertial part (optional): the previous frame or keyframe and the pre-integration from it
  // to `frame`. Without previous_prior_information the previous state is held fixed (ORB-SLAM3
  // tracking against the last keyframe); with it, the previous state is optimised too under a
  // prior with that 15x15 information, ordered [rho, phi, v, b_g, b_a] around `previous`
  // (tracking against the last frame, whose marginal information the last call returned).
  std::optional<BaKeyframe> previous;
  std::optional<PreintegratedImu> imu;
  std::optional<Eigen::Matrix<double, 15, 15>> previous_prior_information;
};

struct MotionOnlyBaReport {
  std::vector<bool> outlier;  // per observation
  int num_inliers = 0;
  int rounds = 0;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_time_s = 0.0;
  bool converged = false;
  // Information of the optimised state at the solution (Gauss-Newton J^T J of the inlier
  // residuals, the previous state marginalised out): 6x6 for the pose alone, or 15x15
  // [rho, phi, v, b_g, b_a] with IMU. Use it as previous_prior_information for the next frame.
  Eigen::MatrixXd information;
};

// Optimises problem->frame (and problem->previous when it has a prior) in place. Rounds,
// chi-square thresholds and solver limits come from `options` (ORB-SLAM3 uses 4 rounds of 10
// iterations); observations are re-classified after every round, so a rejected one can
// return. Throws geoflow::Error on invalid input.
MotionOnlyBaReport motion_only_bundle_adjustment(MotionOnlyBaProblem* problem,
                                                 const BaOptions& options = BaOptions());

}  // namespace geoflow
