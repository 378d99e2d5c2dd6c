// Relative pose error (RPE) over travelled-distance segments (KITTI-style): for each start
// pose, the pose that is L metres further along the ground truth; translation and rotation drift.
#pragma once

#include <vector>

#include "eval/ate.h"
#include "geometry/se3.h"

namespace geoflow {

struct RpeSegmentResult {
  double length_m = 0.0;          // requested segment length
  ErrorStatistics translation_m;  // |translation of (G_i^-1 G_j)^-1 (E_i^-1 E_j)|, count = segments
  ErrorStatistics rotation_deg;   // its rotation angle
};

// est[k], gt[k] are matched poses in time order. A segment starts at every pose i and ends at
// the first j whose ground-truth path length from i reaches L. est_scale multiplies the
// estimate's relative translations (the Sim(3) scale for monocular estimates, else 1).
// Lengths must be finite and > 0, est_scale > 0, sizes equal, else geoflow::Error. A length
// longer than the trajectory gives count 0.
std::vector<RpeSegmentResult> compute_rpe(const std::vector<SE3>& est, const std::vector<SE3>& gt,
                                          const std::vector<double>& lengths_m, double est_scale = 1.0);

// Path length of the positions, in metres.
double path_length(const std::vector<SE3>& poses);

}  // namespace geoflow
