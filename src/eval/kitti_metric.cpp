#include "eval/kitti_metric.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {

namespace {
constexpr double kRadToDeg = 57.295779513082320876798;
}

const std::vector<double>& kitti_devkit_lengths_m() {
  static const std::vector<double> lengths = {100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0};
  return lengths;
}

std::vector<double> kitti_segment_lengths(double path_length_m, bool* devkit) {
  std::vector<double> lengths;
  for (double length : kitti_devkit_lengths_m()) {
    if (length < path_length_m) lengths.push_back(length);
  }
  if (devkit) *devkit = !lengths.empty();
  if (!lengths.empty()) return lengths;
  for (int k = 1; k <= 8; ++k) {
    const double length = std::max(1.0, std::round(path_length_m * k / 10.0));
    if (length < path_length_m && (lengths.empty() || length > lengths.back())) lengths.push_back(length);
  }
  return lengths;
}

KittiMetricResult compute_kitti_metric(const std::vector<SE3>& est, const std::vector<SE3>& gt,
                                       std::vector<double> lengths_m, std::size_t step, double est_scale) {
  if (est.size() != gt.size()) {
    throw Error("KITTI metric: " + std::to_string(est.size()) + " estimated but " + std::to_string(gt.size()) +
                " ground-truth poses");
  }
  if (step == 0) throw Error("KITTI metric: the step between first poses must be >= 1");
  if (!(est_scale > 0.0) || !std::isfinite(est_scale)) throw Error("KITTI metric: estimate scale must be positive");
  std::vector<double> dist(gt.size(), 0.0);
  for (std::size_t i = 1; i < gt.size(); ++i) {
    dist[i] = dist[i - 1] + (gt[i].translation() - gt[i - 1].translation()).norm();
  }
  KittiMetricResult result;
  result.step = step;
  if (lengths_m.empty()) {
    lengths_m = kitti_segment_lengths(gt.empty() ? 0.0 : dist.back(), &result.devkit_lengths);
  } else {
    const std::vector<double>& devkit = kitti_devkit_lengths_m();
    result.devkit_lengths = lengths_m == devkit;
    result.lengths_given = true;
  }
  for (double length : lengths_m) {
    if (!(length > 0.0) || !std::isfinite(length)) {
      throw Error("KITTI metric: sub-sequence length must be a positive number of metres, got " +
                  std::to_string(length));
    }
  }
  result.lengths_m = lengths_m;

  double t_sum = 0.0, r_sum = 0.0;
  for (double length : lengths_m) {
    KittiLengthError e;
    e.length_m = length;
    double t_len = 0.0, r_len = 0.0;
    for (std::size_t i = 0; i < gt.size(); i += step) {
      // The first pose whose distance from i exceeds the length (strictly, as the devkit).
      const auto it = std::upper_bound(dist.begin() + static_cast<std::ptrdiff_t>(i), dist.end(), dist[i] + length);
      if (it == dist.end()) continue;
      const std::size_t j = static_cast<std::size_t>(it - dist.begin());
      const SE3 rel_gt = gt[i].inverse() * gt[j];
      SE3 rel_est = est[i].inverse() * est[j];
      rel_est.translation() *= est_scale;
      const SE3 err = rel_gt.inverse() * rel_est;
      const double t_err = err.translation().norm() / length;
      const double r_err = so3_log(err.quaternion()).norm() / length;
      t_len += t_err;
      r_len += r_err;
      ++e.count;
    }
    if (e.count > 0) {
      e.translation_percent = 100.0 * t_len / static_cast<double>(e.count);
      e.rotation_deg_per_100m = 100.0 * kRadToDeg * r_len / static_cast<double>(e.count);
    }
    t_sum += t_len;
    r_sum += r_len;
    result.count += e.count;
    result.per_length.push_back(e);
  }
  if (result.count > 0) {
    result.translation_percent = 100.0 * t_sum / static_cast<double>(result.count);
    result.rotation_deg_per_100m = 100.0 * kRadToDeg * r_sum / static_cast<double>(result.count);
  }
  return result;
}

}  // namespace geoflow
