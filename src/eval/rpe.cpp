#include "eval/rpe.h"

#include <cmath>
#include <string>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {

namespace {
constexpr double kRadToDeg = 57.295779513082320876798;
}

double path_length(const std::vector<SE3>& poses) {
  double d = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) d += (poses[i].translation() - poses[i - 1].translation()).norm();
  return d;
}

std::vector<RpeSegmentResult> compute_rpe(const std::vector<SE3>& est, const std::vector<SE3>& gt,
                                          const std::vector<double>& lengths_m, double est_scale) {
  if (est.size() != gt.size()) {
    throw Error("RPE: " + std::to_string(est.size()) + " estimated but " + std::to_string(gt.size()) +
                " ground-truth poses");
  }
  if (!(est_scale > 0.0) || !std::isfinite(est_scale)) throw Error("RPE: estimate scale must be positive");
  // Cumulative ground-truth distance; non-decreasing, so segment ends move forward monotonically.
  std::vector<double> dist(gt.size(), 0.0);
  for (std::size_t i = 1; i < gt.size(); ++i) {
    dist[i] = dist[i - 1] + (gt[i].translation() - gt[i - 1].translation()).norm();
  }
  std::vector<RpeSegmentResult> results;
  for (double length : lengths_m) {
    if (!(length > 0.0) || !std::isfinite(length)) {
      throw Error("RPE: segment length must be a positive number of metres, got " + std::to_string(length));
    }
    std::vector<double> t_err, r_err;
    std::size_t j = 0;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      if (j <= i) j = i + 1;
      while (j < gt.size() && dist[j] - dist[i] < length) ++j;
      if (j >= gt.size()) break;  // later starts reach even less far
      const SE3 rel_gt = gt[i].inverse() * gt[j];
      SE3 rel_est = est[i].inverse() * est[j];
      rel_est.translation() *= est_scale;
      const SE3 err = rel_gt.inverse() * rel_est;
      t_err.push_back(err.translation().norm());
      r_err.push_back(so3_log(err.quaternion()).norm() * kRadToDeg);
    }
    RpeSegmentResult r;
    r.length_m = length;
    r.translation_m = compute_error_statistics(std::move(t_err));
    r.rotation_deg = compute_error_statistics(std::move(r_err));
    results.push_back(r);
  }
  return results;
}

}  // namespace geoflow
