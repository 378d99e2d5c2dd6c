#include "io/kitti_files.h"

#include <Eigen/Dense>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/error.h"
#include "io/calibration.h"
#include "io/file_checks.h"
#include "io/text_table.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

// The folder itself for "a/b/" as for "a/b", made absolute so that ".." climbs real folders.
fs::path normal_dir(const std::string& dir) {
  fs::path p = fs::absolute(fs::path(dir)).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

Matrix34d parse_matrix34(const std::vector<std::string>& fields, std::size_t first, const std::string& file,
                         int line, const std::string& what) {
  Matrix34d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      const std::size_t i = first + static_cast<std::size_t>(4 * r + c);
      M(r, c) = parse_double_field(fields[i], file, line,
                                   what + " value " + std::to_string(4 * r + c + 1) + " (row " +
                                       std::to_string(r) + ", column " + std::to_string(c) + ")");
    }
  }
  return M;
}

// Rectified KITTI matrices are exactly [fx 0 cx; 0 fy cy; 0 0 1] on the left (as published, to
// the 12 digits written); a tolerance of 1e-9 relative to fx only forgives printing noise.
void check_rectified(const KittiRectifiedCamera& cam, const std::string& file) {
  const Matrix34d& P = cam.P;
  if (!(P(0, 0) > 0.0) || !(P(1, 1) > 0.0)) {
    std::ostringstream msg;
    msg << cam.key << ": focal lengths must be positive, got fx = P[0,0] = " << P(0, 0)
        << ", fy = P[1,1] = " << P(1, 1);
    throw InputError(file, msg.str(), cam.line);
  }
  const double tol = 1e-9 * P(0, 0);
  const bool rectified = std::abs(P(0, 1)) <= tol && std::abs(P(1, 0)) <= tol && std::abs(P(2, 0)) <= 1e-9 &&
                         std::abs(P(2, 1)) <= 1e-9 && std::abs(P(2, 2) - 1.0) <= 1e-9;
  if (!rectified) {
    std::ostringstream msg;
    msg << cam.key << ": expected a rectified projection matrix [fx 0 cx tx; 0 fy cy ty; 0 0 1 tz], got left block ["
        << P(0, 0) << " " << P(0, 1) << " " << P(0, 2) << "; " << P(1, 0) << " " << P(1, 1) << " " << P(1, 2)
        << "; " << P(2, 0) << " " << P(2, 1) << " " << P(2, 2) << "]";
    throw InputError(file, msg.str(), cam.line);
  }
}

}  // namespace

Eigen::Vector3d KittiRectifiedCamera::center() const {
  Eigen::Matrix3d K = P.leftCols<3>();
  return -(K.inverse() * P.col(3));
}

KittiCalibration read_kitti_calib(const std::string& path) {
  std::map<int, KittiRectifiedCamera> cameras;
  std::map<std::string, int> seen;  // key -> line
  for (const TextLine& line : read_text_lines(path)) {
    const std::size_t colon = line.text.find(':');
    const std::string key = colon == std::string::npos ? "" : line.text.substr(0, colon);
    if (colon == std::string::npos || key.empty() || key.find_first_of(" \t") != std::string::npos) {
      throw InputError(path, "expected 'KEY: 12 numbers' (e.g. 'P0: ...'), got " + line_excerpt(line.text), line.number);
    }
    const bool is_p = key.size() == 2 && key[0] == 'P' && key[1] >= '0' && key[1] <= '3';
    if (!is_p && key != "Tr") continue;  // other keys (e.g. Tr_imu_velo) are not used
    if (seen.count(key)) {
      throw InputError(path, key + " given twice (first on line " + std::to_string(seen[key]) + ")", line.number);
    }
    seen[key] = line.number;
    const std::vector<std::string> fields = split_fields(line.text.substr(colon + 1), ' ');
    if (fields.size() != 12) {
      throw InputError(path,
                       key + ": expected 12 numbers (a 3x4 matrix, row-major), got " + std::to_string(fields.size()),
                       line.number);
    }
    const Matrix34d M = parse_matrix34(fields, 0, path, line.number, key);
    if (!is_p) continue;  // Tr (velodyne -> cam0) is checked for numbers, not used
    KittiRectifiedCamera cam;
    cam.key = key;
    cam.P = M;
    cam.line = line.number;
    check_rectified(cam, path);
    cameras[key[1] - '0'] = cam;
  }
  KittiCalibration calib;
  for (int k = 0; k < 2; ++k) {
    if (!cameras.count(k)) {
      throw InputError(path, "no P" + std::to_string(k) + " line: a KITTI odometry calib.txt has P0 and P1 "
                                                           "(the rectified gray stereo pair)");
    }
  }
  for (const auto& [k, cam] : cameras) {
    if (k != static_cast<int>(calib.cameras.size())) {
      throw InputError(path, cam.key + " without P" + std::to_string(calib.cameras.size()), cam.line);
    }
    calib.cameras.push_back(cam);
  }
  return calib;
}

std::vector<int64_t> read_kitti_times(const std::string& path) {
  std::vector<int64_t> times;
  int64_t previous_t = 0;
  int previous_line = 0;
  for (const TextLine& line : read_text_lines(path)) {
    const std::vector<std::string> fields = split_fields(line.text, ' ');
    if (fields.size() != 1) {
      throw InputError(path, "expected one time in seconds per line, got " + std::to_string(fields.size()) +
                                 " fields: " + line_excerpt(line.text),
                       line.number);
    }
    const int64_t t = parse_seconds_to_ns(fields[0], path, line.number, "time");
    check_increasing_timestamp(t, previous_t, previous_line, path, line.number);
    previous_t = t;
    previous_line = line.number;
    times.push_back(t);
  }
  if (times.empty()) throw InputError(path, "no times (one time in seconds per frame expected)");
  return times;
}

std::vector<SE3> read_kitti_poses(const std::string& path) {
  std::vector<SE3> poses;
  for (const TextLine& line : read_text_lines(path)) {
    const std::vector<std::string> fields = split_fields(line.text, ' ');
    if (fields.size() != 12) {
      throw InputError(path,
                       "expected 12 numbers per line (3x4 pose, row-major), got " + std::to_string(fields.size()),
                       line.number);
    }
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topRows<3>() = parse_matrix34(fields, 0, path, line.number, "pose");
    poses.push_back(se3_from_matrix_checked(T, path, "pose", line.number));
  }
  if (poses.empty()) throw InputError(path, "no poses");
  return poses;
}

Trajectory read_kitti_trajectory(const std::string& poses_path, const std::string& times_path) {
  const std::vector<SE3> poses = read_kitti_poses(poses_path);
  const std::vector<int64_t> times = read_kitti_times(times_path);
  if (poses.size() != times.size()) {
    throw InputError(poses_path, "has " + std::to_string(poses.size()) + " poses but " + times_path + " has " +
                                     std::to_string(times.size()) + " times (one pose per frame expected)");
  }
  Trajectory trajectory;
  trajectory.reserve(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) trajectory.push_back({times[i], poses[i]});
  return trajectory;
}

bool looks_like_kitti_poses(const std::string& path) {
  std::ifstream in(path);
  if (!in) return false;
  std::string raw;
  while (std::getline(in, raw)) {
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    const std::vector<std::string> fields = split_fields(raw, ' ');
    if (fields.empty() || fields[0][0] == '#') continue;
    return raw.find(',') == std::string::npos && fields.size() == 12;
  }
  return false;
}

std::string kitti_times_for_poses(const std::string& poses_path) {
  const fs::path poses = fs::absolute(fs::path(poses_path)).lexically_normal();
  const fs::path times = poses.parent_path().parent_path() / "sequences" / poses.stem() / "times.txt";
  return is_file(times) ? times.string() : "";
}

std::string kitti_poses_for_sequence(const std::string& sequence_dir) {
  const fs::path seq = normal_dir(sequence_dir);
  const fs::path poses = seq.parent_path().parent_path() / "poses" / (seq.filename().string() + ".txt");
  return is_file(poses) ? poses.string() : "";
}

}  // namespace geoflow
