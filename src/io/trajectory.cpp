#include "io/trajectory.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>

#include "common/atomic_file.h"
#include "common/error.h"
#include "io/text_table.h"

namespace geoflow {
namespace {

constexpr int kTumColumns = 8;
constexpr int kEurocColumns = 17;
// Files round quaternions to a few digits; a norm further than this from 1 is a wrong column
// or a corrupt row, not rounding.
constexpr double kQuaternionNormTolerance = 1e-2;

const char* const kEurocHeader =
    "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
    "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
    "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
    "b_a_RS_S_z [m s^-2]";

void check_column_count(const std::vector<std::string>& fields, int expected, const char* format,
                        const std::string& path, int line) {
  if (static_cast<int>(fields.size()) != expected) {
    throw InputError(path,
                     std::string("expected ") + std::to_string(expected) + " columns (" + format + "), got " +
                         std::to_string(fields.size()),
                     line);
  }
}

Eigen::Vector3d parse_vector(const std::vector<std::string>& f, std::size_t first, const std::string& path,
                             int line, const char* name) {
  Eigen::Vector3d v;
  const char* axes[3] = {" x", " y", " z"};
  for (int k = 0; k < 3; ++k) v[k] = parse_double_field(f[first + k], path, line, std::string(name) + axes[k]);
  return v;
}

Eigen::Quaterniond checked_quaternion(double w, double x, double y, double z, const std::string& path, int line) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (std::abs(n - 1.0) > kQuaternionNormTolerance) {
    throw InputError(path, "quaternion norm " + std::to_string(n) + " is not 1 (expected a unit quaternion)", line);
  }
  return q.normalized();
}

void check_lines_not_empty(const std::vector<TextLine>& lines, const std::string& path) {
  if (lines.empty()) throw InputError(path, "contains no poses");
}

Trajectory parse_tum(const std::vector<TextLine>& lines, const std::string& path) {
  check_lines_not_empty(lines, path);
  Trajectory out;
  out.reserve(lines.size());
  int previous_line = 0;
  for (const TextLine& l : lines) {
    const std::vector<std::string> f = split_fields(l.text, ' ');
    check_column_count(f, kTumColumns, "TUM: t tx ty tz qx qy qz qw", path, l.number);
    StampedPose pose;
    pose.t_ns = parse_seconds_to_ns(f[0], path, l.number, "timestamp");
    if (!out.empty()) check_increasing_timestamp(pose.t_ns, out.back().t_ns, previous_line, path, l.number);
    const Eigen::Vector3d t = parse_vector(f, 1, path, l.number, "position");
    const double qx = parse_double_field(f[4], path, l.number, "qx");
    const double qy = parse_double_field(f[5], path, l.number, "qy");
    const double qz = parse_double_field(f[6], path, l.number, "qz");
    const double qw = parse_double_field(f[7], path, l.number, "qw");
    pose.T_w_b = SE3(checked_quaternion(qw, qx, qy, qz, path, l.number), t);
    out.push_back(pose);
    previous_line = l.number;
  }
  return out;
}

std::vector<GroundTruthState> parse_euroc(const std::vector<TextLine>& lines, const std::string& path) {
  check_lines_not_empty(lines, path);
  std::vector<GroundTruthState> out;
  out.reserve(lines.size());
  int previous_line = 0;
  for (const TextLine& l : lines) {
    const std::vector<std::string> f = split_fields(l.text, ',');
    check_column_count(f, kEurocColumns, "EuRoC ground truth: t_ns, p xyz, q wxyz, v xyz, b_w xyz, b_a xyz",
                       path, l.number);
    GroundTruthState s;
    s.t_ns = parse_int64_field(f[0], path, l.number, "timestamp [ns]");
    if (!out.empty()) check_increasing_timestamp(s.t_ns, out.back().t_ns, previous_line, path, l.number);
    const Eigen::Vector3d p = parse_vector(f, 1, path, l.number, "position");
    const double qw = parse_double_field(f[4], path, l.number, "q_w");
    const double qx = parse_double_field(f[5], path, l.number, "q_x");
    const double qy = parse_double_field(f[6], path, l.number, "q_y");
    const double qz = parse_double_field(f[7], path, l.number, "q_z");
    s.T_w_b = SE3(checked_quaternion(qw, qx, qy, qz, path, l.number), p);
    s.v_w = parse_vector(f, 8, path, l.number, "velocity");
    s.b_g = parse_vector(f, 11, path, l.number, "gyro bias");
    s.b_a = parse_vector(f, 14, path, l.number, "accel bias");
    out.push_back(s);
    previous_line = l.number;
  }
  return out;
}

// Shortest decimal form that parses back to the same double.
std::string exact(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string seconds_9_decimals(int64_t t_ns) {
  const bool negative = t_ns < 0;
  // Magnitude in unsigned arithmetic so INT64_MIN is safe too.
  const uint64_t mag = negative ? uint64_t(0) - static_cast<uint64_t>(t_ns) : static_cast<uint64_t>(t_ns);
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%s%llu.%09llu", negative ? "-" : "",
                static_cast<unsigned long long>(mag / 1000000000ULL),
                static_cast<unsigned long long>(mag % 1000000000ULL));
  return buf;
}

void check_writable_pose(int64_t t_ns, const SE3& T, std::size_t index, int64_t previous_t_ns,
                         const std::string& path) {
  if (!T.translation().allFinite() || !T.quaternion().coeffs().allFinite()) {
    throw Error("cannot write " + path + ": pose " + std::to_string(index) + " is not finite");
  }
  if (index > 0 && t_ns <= previous_t_ns) {
    throw Error("cannot write " + path + ": timestamp " + std::to_string(t_ns) + " ns of pose " +
                std::to_string(index) + " is not after the previous one");
  }
}


}  // namespace

Trajectory read_tum_trajectory(const std::string& path) { return parse_tum(read_text_lines(path), path); }

std::vector<GroundTruthState> read_euroc_groundtruth(const std::string& path) {
  return parse_euroc(read_text_lines(path), path);
}

Trajectory to_trajectory(const std::vector<GroundTruthState>& states) {
  Trajectory out;
  out.reserve(states.size());
  for (const GroundTruthState& s : states) out.push_back({s.t_ns, s.T_w_b});
  return out;
}

Trajectory read_trajectory(const std::string& path) {
  const std::vector<TextLine> lines = read_text_lines(path);
  check_lines_not_empty(lines, path);
  if (lines.front().text.find(',') != std::string::npos) return to_trajectory(parse_euroc(lines, path));
  return parse_tum(lines, path);
}

void write_tum_trajectory(const std::string& path, const Trajectory& trajectory) {
  std::ostringstream out;
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& p = trajectory[i];
    check_writable_pose(p.t_ns, p.T_w_b, i, i > 0 ? trajectory[i - 1].t_ns : 0, path);
    const Eigen::Vector3d& t = p.T_w_b.translation();
    const Eigen::Quaterniond& q = p.T_w_b.quaternion();
    if (p.coasted) out << "# coasted\n";
    out << seconds_9_decimals(p.t_ns) << ' ' << exact(t.x()) << ' ' << exact(t.y()) << ' ' << exact(t.z()) << ' '
        << exact(q.x()) << ' ' << exact(q.y()) << ' ' << exact(q.z()) << ' ' << exact(q.w()) << '\n';
  }
  write_file_atomically(path, out.str());  // the old file stays whole if this fails
}

void write_euroc_groundtruth(const std::string& path, const std::vector<GroundTruthState>& states) {
  std::ostringstream out;
  out << kEurocHeader << '\n';
  for (std::size_t i = 0; i < states.size(); ++i) {
    const GroundTruthState& s = states[i];
    check_writable_pose(s.t_ns, s.T_w_b, i, i > 0 ? states[i - 1].t_ns : 0, path);
    if (!s.v_w.allFinite() || !s.b_g.allFinite() || !s.b_a.allFinite()) {
      throw Error("cannot write " + path + ": state " + std::to_string(i) + " is not finite");
    }
    const Eigen::Vector3d& p = s.T_w_b.translation();
    const Eigen::Quaterniond& q = s.T_w_b.quaternion();
    out << s.t_ns;
    for (double v : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), s.v_w.x(), s.v_w.y(), s.v_w.z(), s.b_g.x(),
                     s.b_g.y(), s.b_g.z(), s.b_a.x(), s.b_a.y(), s.b_a.z()}) {
      out << ',' << exact(v);
    }
    out << '\n';
  }
  write_file_atomically(path, out.str());  // the old file stays whole if this fails
}

bool interpolate_pose(const Trajectory& trajectory, int64_t t, int64_t max_gap_ns, SE3* pose) {
  if (trajectory.empty() || pose == nullptr) return false;
  const auto it = std::lower_bound(trajectory.begin(), trajectory.end(), t,
                                   [](const StampedPose& p, int64_t time) { return p.t_ns < time; });
  const std::size_t hi = static_cast<std::size_t>(it - trajectory.begin());
  if (hi < trajectory.size() && trajectory[hi].t_ns == t) {
    *pose = trajectory[hi].T_w_b;
    return true;
  }
  const bool has_lo = hi > 0 && t - trajectory[hi - 1].t_ns <= max_gap_ns;
  const bool has_hi = hi < trajectory.size() && trajectory[hi].t_ns - t <= max_gap_ns;
  if (has_lo && has_hi) {
    const double a = double(t - trajectory[hi - 1].t_ns) / double(trajectory[hi].t_ns - trajectory[hi - 1].t_ns);
    const SE3& p0 = trajectory[hi - 1].T_w_b;
    const SE3& p1 = trajectory[hi].T_w_b;
    *pose = SE3(p0.quaternion().slerp(a, p1.quaternion()),
                (1.0 - a) * p0.translation() + a * p1.translation());
    return true;
  }
  if (has_lo || has_hi) {
    *pose = has_lo ? trajectory[hi - 1].T_w_b : trajectory[hi].T_w_b;
    return true;
  }
  return false;
}

}  // namespace geoflow
