#include "eval/ate.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {

namespace {
constexpr double kRadToDeg = 57.295779513082320876798;
}

const char* to_string(AlignmentMode mode) {
  switch (mode) {
    case AlignmentMode::kNone: return "none";
    case AlignmentMode::kSE3: return "se3";
    case AlignmentMode::kSim3: return "sim3";
  }
  return "unknown";
}

AlignmentMode parse_alignment_mode(const std::string& text) {
  std::string lower;
  for (char c : text) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "none") return AlignmentMode::kNone;
  if (lower == "se3") return AlignmentMode::kSE3;
  if (lower == "sim3") return AlignmentMode::kSim3;
  throw Error("unknown alignment '" + text + "' (expected se3, sim3 or none)");
}

ErrorStatistics compute_error_statistics(std::vector<double> errors) {
  ErrorStatistics s;
  s.count = errors.size();
  if (errors.empty()) return s;
  double sum = 0.0, sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
    s.max = std::max(s.max, e);
  }
  const double n = static_cast<double>(errors.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  const std::size_t mid = errors.size() / 2;
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(mid), errors.end());
  s.median = errors[mid];
  if (errors.size() % 2 == 0) {
    s.median = 0.5 * (s.median + *std::max_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return s;
}

AteResult compute_ate(const std::vector<SE3>& est, const std::vector<SE3>& gt, AlignmentMode mode) {
  if (est.size() != gt.size()) {
    throw Error("ATE: " + std::to_string(est.size()) + " estimated but " + std::to_string(gt.size()) +
                " ground-truth poses");
  }
  AteResult result;
  result.mode = mode;
  if (mode != AlignmentMode::kNone) {
    std::vector<Eigen::Vector3d> p_est, p_gt;
    p_est.reserve(est.size());
    p_gt.reserve(gt.size());
    for (std::size_t i = 0; i < est.size(); ++i) {
      p_est.push_back(est[i].translation());
      p_gt.push_back(gt[i].translation());
    }
    result.S_gt_est = align_umeyama(p_est, p_gt, mode == AlignmentMode::kSim3).transform;
  }
  std::vector<double> t_err, r_err;
  t_err.reserve(est.size());
  r_err.reserve(est.size());
  const Eigen::Quaterniond q_S = result.S_gt_est.T_target_source.quaternion();
  for (std::size_t i = 0; i < est.size(); ++i) {
    t_err.push_back((gt[i].translation() - result.S_gt_est.apply(est[i].translation())).norm());
    const Eigen::Quaterniond q_err = gt[i].quaternion().conjugate() * (q_S * est[i].quaternion());
    r_err.push_back(so3_log(q_err).norm() * kRadToDeg);
  }
  result.translation_m = compute_error_statistics(std::move(t_err));
  result.rotation_deg = compute_error_statistics(std::move(r_err));
  return result;
}

}  // namespace geoflow
