// Trajectory evaluation end to end: associate timestamps, ATE after SE3/Sim3 (and optionally no)
// alignment, RPE per segment length, and the report as JSON (stable keys) or readable text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/association.h"
#include "eval/ate.h"
#include "eval/kitti_metric.h"
#include "eval/rpe.h"
#include "io/trajectory.h"

namespace geoflow {

struct EvaluationOptions {
  int64_t max_dt_ns = kDefaultMaxAssociationDtNs;
  // The primary alignment: its scale is applied to the estimate for RPE (1 unless sim3), and
  // kNone adds the unaligned ATE. SE3 and Sim3 ATE are always computed.
  AlignmentMode alignment = AlignmentMode::kSE3;
  std::vector<double> rpe_lengths_m = {1.0, 2.0, 5.0, 10.0};
  // KITTI's relative metric (on for KITTI ground truth), with the primary alignment's scale like
  // the RPE; lengths empty = kitti_segment_lengths of the matched ground-truth path.
  bool kitti_metric = false;
  std::vector<double> kitti_lengths_m;
};

struct EvaluationReport {
  AlignmentMode alignment = AlignmentMode::kSE3;
  int64_t max_dt_ns = 0;
  std::size_t est_count = 0;
  std::size_t gt_count = 0;
  std::size_t matched_count = 0;
  double matched_fraction = 0.0;     // matched / estimated poses
  double gt_matched_fraction = 0.0;  // matched / ground-truth poses
  double gt_length_m = 0.0;          // ground-truth path length over the matched poses
  AteResult ate_se3;
  AteResult ate_sim3;
  std::optional<AteResult> ate_none;  // only when alignment == kNone
  double rpe_scale = 1.0;
  std::vector<RpeSegmentResult> rpe;
  std::optional<KittiMetricResult> kitti;  // only with options.kitti_metric
};

// Throws geoflow::Error when fewer than 3 poses match (the message gives both time ranges) or
// the matched positions are collinear.
EvaluationReport evaluate_trajectory(const Trajectory& est, const Trajectory& gt,
                                     const EvaluationOptions& options = EvaluationOptions());

// Keys (documented in docs/eval.md): alignment, max_dt_s, matched.{count,fraction,est_count,
// gt_count,gt_fraction}, gt_length_m, ate.{se3,sim3[,none]}.{rmse,mean,median,max,scale,
// rot_rmse_deg,rot_mean_deg,rot_median_deg,rot_max_deg}, rpe_scale, rpe[] of {length_m, count,
// trans_rmse_m, trans_mean_m, trans_median_m, trans_max_m, rot_rmse_deg, rot_mean_deg,
// rot_median_deg, rot_max_deg} (statistics null when count is 0), and with the KITTI metric
// kitti.{lengths_m, devkit_lengths, step, count, trans_err_percent, rot_err_deg_per_100m,
// per_length[] of {length_m, count, trans_err_percent, rot_err_deg_per_100m}} (null when count 0).
nlohmann::json to_json(const EvaluationReport& report);

// Human-readable lines: matched, "ATE 6-DoF (SE3)", "ATE 7-DoF (Sim3)", ["ATE none"], one
// "RPE <L> m" line per length, ["KITTI ..." lines]. Same numbers as the JSON, printed with 6
// decimals.
std::string format_report(const EvaluationReport& report);

}  // namespace geoflow
