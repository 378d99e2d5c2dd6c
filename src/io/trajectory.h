// Trajectory files: TUM (`t tx ty tz qx qy qz qw`, t in seconds) and EuRoC ground-truth CSV
// (17 columns, t in ns, quaternion w x y z), read strictly with file:line errors, and written.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/se3.h"

namespace geoflow {

struct StampedPose {
  int64_t t_ns = 0;
  SE3 T_w_b;
  // A guess, not a tracked pose (the IMU or the motion model carried it while tracking was
  // lost); write_tum_trajectory marks it with a "# coasted" comment line before it.
  bool coasted = false;
};
using Trajectory = std::vector<StampedPose>;

// EuRoC's state_groundtruth_estimate0/data.csv row: pose, velocity in world, gyro and accel
// biases (b_w_RS_S, b_a_RS_S in EuRoC's names).
struct GroundTruthState {
  int64_t t_ns = 0;
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
};

// TUM: blank lines and '#' comments skipped; exactly 8 whitespace-separated numbers per line;
// the decimal timestamp is parsed exactly into ns. Throws InputError (file, line) for a missing
// file, a wrong column count, a non-number/NaN/inf, a quaternion whose norm is not ~1, a
// duplicate or out-of-order timestamp, or a file without poses.
Trajectory read_tum_trajectory(const std::string& path);
// Timestamps with 9 decimals, values in shortest round-trip form (reads back bit-exactly). A
// coasted pose is preceded by the comment line "# coasted" (TUM readers skip comments). Atomic
// (common/atomic_file.h): a failed write leaves the old file.
// Throws geoflow::Error if the file cannot be written or timestamps are not increasing.
void write_tum_trajectory(const std::string& path, const Trajectory& trajectory);

// EuRoC ground truth: '#' header, 17 comma-separated columns (t_ns, p, q_wxyz, v, b_w, b_a).
// Same checks as the TUM reader.
std::vector<GroundTruthState> read_euroc_groundtruth(const std::string& path);
void write_euroc_groundtruth(const std::string& path, const std::vector<GroundTruthState>& states);

// Either format, told apart by the first data line (commas: EuRoC CSV, else TUM).
Trajectory read_trajectory(const std::string& path);

// Poses only, dropping velocity and biases.
Trajectory to_trajectory(const std::vector<GroundTruthState>& states);

// The pose at t from a time-ordered trajectory (translation interpolated linearly, rotation by
// slerp) when samples lie within max_gap_ns on both sides, or the one sample within max_gap_ns
// of t; false otherwise.
bool interpolate_pose(const Trajectory& trajectory, int64_t t, int64_t max_gap_ns, SE3* pose);

}  // namespace geoflow
