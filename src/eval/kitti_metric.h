// KITTI's odometry metric: translational error (%) and rotational error (deg/100 m) of the
// relative pose over sub-sequences of fixed travelled length, averaged as the KITTI devkit does.
#pragma once

#include <cstddef>
#include <vector>

#include "geometry/se3.h"

namespace geoflow {

// The devkit's sub-sequence lengths: 100, 200, ..., 800 m.
const std::vector<double>& kitti_devkit_lengths_m();

// Lengths for a path of `path_length_m`: the devkit lengths shorter than the path; when none is,
// 8 lengths evenly spaced from 10% to 80% of the path, each rounded to 1 m (at least 1 m,
// repeats removed; empty for a path of 1 m or less). *devkit (optional) says which case it was.
std::vector<double> kitti_segment_lengths(double path_length_m, bool* devkit = nullptr);

struct KittiLengthError {
  double length_m = 0.0;
  std::size_t count = 0;             // sub-sequences of this length
  double translation_percent = 0.0;  // mean over them (0 when count is 0)
  double rotation_deg_per_100m = 0.0;
};

struct KittiMetricResult {
  std::vector<double> lengths_m;   // the lengths used
  bool devkit_lengths = true;      // the devkit's (all or those that fit)
  bool lengths_given = false;      // the caller's lengths, not chosen from the path length
  std::size_t step = 10;           // first poses every `step` poses
  std::size_t count = 0;           // sub-sequences over all lengths
  // Means over all sub-sequences of all lengths (the devkit's headline figures); 0 when count is 0.
  double translation_percent = 0.0;
  double rotation_deg_per_100m = 0.0;
  std::vector<KittiLengthError> per_length;
};

// est[k], gt[k] are matched poses in time order. For every first pose i = 0, step, 2 step, ...
// and every length L, the last pose j is the first whose ground-truth path length from i exceeds
// L (none: no sub-sequence). The error pose is (G_i^-1 G_j)^-1 (E_i^-1 E_j), est_scale
// multiplying the estimate's relative translation; t_err = |its translation| / L, r_err = its
// rotation angle / L. Lengths: `lengths_m`, or kitti_segment_lengths(path length) when empty.
// Throws geoflow::Error for unequal sizes, step 0, est_scale <= 0 or a length <= 0.
KittiMetricResult compute_kitti_metric(const std::vector<SE3>& est, const std::vector<SE3>& gt,
                                       std::vector<double> lengths_m = {}, std::size_t step = 10,
                                       double est_scale = 1.0);

}  // namespace geoflow
