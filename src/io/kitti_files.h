// KITTI odometry text files: calib.txt (rectified projection matrices P0..P3, optional Tr),
// times.txt (one time in seconds per frame) and poses/NN.txt (3x4 row-major T_w_c0 per frame).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/se3.h"
#include "io/trajectory.h"

namespace geoflow {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

// One rectified camera of calib.txt: P = K [I | t] with K = [fx 0 cx; 0 fy cy; 0 0 1].
struct KittiRectifiedCamera {
  std::string key;  // "P0", "P1", ...
  Matrix34d P = Matrix34d::Zero();
  int line = 0;
  double fx() const { return P(0, 0); }
  double fy() const { return P(1, 1); }
  double cx() const { return P(0, 2); }
  double cy() const { return P(1, 2); }
  // Camera centre in the rectified reference frame (cam0's for the odometry files):
  // -K^-1 P[:,3]; for P1 that is (b, 0, 0) with the baseline b = -P1[0,3] / fx.
  Eigen::Vector3d center() const;
};

struct KittiCalibration {
  std::vector<KittiRectifiedCamera> cameras;  // P0, P1, ... in index order, without gaps
};

// `KEY: v1 ... v12` lines (KEY = P0..P3 or Tr; other keys are ignored). Throws InputError naming
// the file and line for a missing file, a line without `KEY:`, a wrong number count, a value that
// is not a finite number, a left 3x3 block that is not [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0,
// a repeated key, and when P0 or P1 is absent (or P(k) without P(k-1)).
KittiCalibration read_kitti_calib(const std::string& path);

// One time in seconds per line (exponent notation as written by the devkit), strictly
// increasing; InputError (file, line) otherwise or when the file has no times.
std::vector<int64_t> read_kitti_times(const std::string& path);

// One pose per line: 12 numbers, the row-major top 3x4 block of T_w_c0. InputError (file, line)
// for a wrong number count, a non-finite value or a block that is not a rotation (see
// se3_from_matrix_checked), or a file without poses.
std::vector<SE3> read_kitti_poses(const std::string& path);

// The poses stamped with times.txt; InputError naming the poses file when the counts differ.
Trajectory read_kitti_trajectory(const std::string& poses_path, const std::string& times_path);

// Whether the first data line of the file has 12 blank-separated fields (a KITTI poses file;
// TUM has 8, EuRoC CSV commas). False for an unreadable or empty file.
bool looks_like_kitti_poses(const std::string& path);

// The official layout: dataset/poses/NN.txt beside dataset/sequences/NN.
// <poses>/../sequences/<NN>/times.txt, "" when that file does not exist.
std::string kitti_times_for_poses(const std::string& poses_path);
// <sequence>/../../poses/<NN>.txt, "" when that file does not exist.
std::string kitti_poses_for_sequence(const std::string& sequence_dir);

}  // namespace geoflow
