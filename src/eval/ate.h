// Absolute trajectory error (ATE) of matched estimated and ground-truth poses after an SE(3)
// (6-DoF), Sim(3) (7-DoF) or no alignment, with rmse/mean/median/max statistics.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "geometry/se3.h"
#include "geometry/umeyama.h"

namespace geoflow {

enum class AlignmentMode { kNone, kSE3, kSim3 };

const char* to_string(AlignmentMode mode);  // "none", "se3", "sim3"
// Accepts "none", "se3", "sim3" (case-insensitive); anything else -> geoflow::Error.
AlignmentMode parse_alignment_mode(const std::string& text);

struct ErrorStatistics {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;  // mean of the two middle values for an even count
  double max = 0.0;
};

// Statistics of a list of non-negative errors (all zero for an empty list).
ErrorStatistics compute_error_statistics(std::vector<double> errors);

struct AteResult {
  AlignmentMode mode = AlignmentMode::kSE3;
  // Maps estimate positions into the ground-truth world: p_gt ~ S(p_est). Identity for kNone.
  Sim3Transform S_gt_est;
  ErrorStatistics translation_m;  // |p_gt - S(p_est)|
  ErrorStatistics rotation_deg;   // angle of R_gt^T R_S R_est
};

// est[i] and gt[i] are the matched poses T_w_b. SE3/Sim3 alignments fit the positions by
// Umeyama least squares; they throw geoflow::Error for fewer than 3 pairs or collinear
// positions (a straight-line trajectory leaves the rotation about the line undetermined).
AteResult compute_ate(const std::vector<SE3>& est, const std::vector<SE3>& gt, AlignmentMode mode);

}  // namespace geoflow
