#include "eval/evaluation.h"

#include <cstdio>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

std::string seconds(int64_t t_ns) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.3f", static_cast<double>(t_ns) * 1e-9);
  return buf;
}

nlohmann::json ate_json(const AteResult& a) {
  return {{"rmse", a.translation_m.rmse},         {"mean", a.translation_m.mean},
          {"median", a.translation_m.median},     {"max", a.translation_m.max},
          {"scale", a.S_gt_est.scale},            {"rot_rmse_deg", a.rotation_deg.rmse},
          {"rot_mean_deg", a.rotation_deg.mean},  {"rot_median_deg", a.rotation_deg.median},
          {"rot_max_deg", a.rotation_deg.max}};
}

nlohmann::json value_or_null(std::size_t count, double v) { return count > 0 ? nlohmann::json(v) : nlohmann::json(); }

std::string ate_line(const char* label, const AteResult& a, bool with_scale) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%-18s rmse %.6f m  mean %.6f m  median %.6f m  max %.6f m  rot rmse %.6f deg",
                label, a.translation_m.rmse, a.translation_m.mean, a.translation_m.median, a.translation_m.max,
                a.rotation_deg.rmse);
  std::string line = buf;
  if (with_scale) {
    std::snprintf(buf, sizeof(buf), "  scale %.6f", a.S_gt_est.scale);
    line += buf;
  }
  return line + "\n";
}

std::string kitti_lines(const KittiMetricResult& k) {
  std::string lengths;
  for (double l : k.lengths_m) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%s%g", lengths.empty() ? "" : ",", l);
    lengths += buf;
  }
  std::string out = "KITTI metric: lengths " + (lengths.empty() ? std::string("none") : lengths) + " m (" +
                    (k.lengths_given ? "given"
                     : k.devkit_lengths ? "the devkit's that fit the path"
                                        : "path shorter than 100 m: 10% to 80% of it") +
                    "), first poses every " + std::to_string(k.step) + "\n";
  char buf[256];
  if (k.count == 0) {
    out += "KITTI metric: no sub-sequences (trajectory too short)\n";
    return out;
  }
  std::snprintf(buf, sizeof(buf), "KITTI metric: trans err %.6f %%  rot err %.6f deg/100m  (%zu sub-sequences)\n",
                k.translation_percent, k.rotation_deg_per_100m, k.count);
  out += buf;
  for (const KittiLengthError& e : k.per_length) {
    if (e.count == 0) {
      std::snprintf(buf, sizeof(buf), "KITTI %g m: no sub-sequences\n", e.length_m);
    } else {
      std::snprintf(buf, sizeof(buf), "KITTI %g m: sub-sequences %zu  trans err %.6f %%  rot err %.6f deg/100m\n",
                    e.length_m, e.count, e.translation_percent, e.rotation_deg_per_100m);
    }
    out += buf;
  }
  return out;
}

}  // namespace

EvaluationReport evaluate_trajectory(const Trajectory& est, const Trajectory& gt, const EvaluationOptions& options) {
  std::vector<int64_t> t_est, t_gt;
  t_est.reserve(est.size());
  t_gt.reserve(gt.size());
  for (const StampedPose& p : est) t_est.push_back(p.t_ns);
  for (const StampedPose& p : gt) t_gt.push_back(p.t_ns);
  const std::vector<TimestampMatch> matches = associate_timestamps(t_est, t_gt, options.max_dt_ns);

  EvaluationReport r;
  r.alignment = options.alignment;
  r.max_dt_ns = options.max_dt_ns;
  r.est_count = est.size();
  r.gt_count = gt.size();
  r.matched_count = matches.size();
  if (matches.size() < 3) {
    std::string msg = "only " + std::to_string(matches.size()) + " of " + std::to_string(est.size()) +
                      " estimated poses have a ground-truth pose within " + seconds(options.max_dt_ns) +
                      " s; at least 3 are needed";
    if (!est.empty() && !gt.empty()) {
      msg += " (estimate spans " + seconds(est.front().t_ns) + ".." + seconds(est.back().t_ns) +
             " s, ground truth " + seconds(gt.front().t_ns) + ".." + seconds(gt.back().t_ns) +
             " s: are both in the same clock and unit?)";
    }
    throw Error(msg);
  }
  r.matched_fraction = static_cast<double>(matches.size()) / static_cast<double>(est.size());
  r.gt_matched_fraction = static_cast<double>(matches.size()) / static_cast<double>(gt.size());

  std::vector<SE3> pe, pg;
  pe.reserve(matches.size());
  pg.reserve(matches.size());
  for (const TimestampMatch& m : matches) {
    pe.push_back(est[m.est_index].T_w_b);
    pg.push_back(gt[m.gt_index].T_w_b);
  }
  r.gt_length_m = path_length(pg);
  r.ate_se3 = compute_ate(pe, pg, AlignmentMode::kSE3);
  r.ate_sim3 = compute_ate(pe, pg, AlignmentMode::kSim3);
  if (options.alignment == AlignmentMode::kNone) r.ate_none = compute_ate(pe, pg, AlignmentMode::kNone);
  r.rpe_scale = options.alignment == AlignmentMode::kSim3 ? r.ate_sim3.S_gt_est.scale : 1.0;
  r.rpe = compute_rpe(pe, pg, options.rpe_lengths_m, r.rpe_scale);
  if (options.kitti_metric) r.kitti = compute_kitti_metric(pe, pg, options.kitti_lengths_m, 10, r.rpe_scale);
  return r;
}

nlohmann::json to_json(const EvaluationReport& r) {
  nlohmann::json j;
  j["alignment"] = to_string(r.alignment);
  j["max_dt_s"] = static_cast<double>(r.max_dt_ns) * 1e-9;
  j["matched"] = {{"count", r.matched_count},
                  {"fraction", r.matched_fraction},
                  {"est_count", r.est_count},
                  {"gt_count", r.gt_count},
                  {"gt_fraction", r.gt_matched_fraction}};
  j["gt_length_m"] = r.gt_length_m;
  j["ate"]["se3"] = ate_json(r.ate_se3);
  j["ate"]["sim3"] = ate_json(r.ate_sim3);
  if (r.ate_none) j["ate"]["none"] = ate_json(*r.ate_none);
  j["rpe_scale"] = r.rpe_scale;
  j["rpe"] = nlohmann::json::array();
  for (const RpeSegmentResult& s : r.rpe) {
    const std::size_t n = s.translation_m.count;
    j["rpe"].push_back({{"length_m", s.length_m},
                        {"count", n},
                        {"trans_rmse_m", value_or_null(n, s.translation_m.rmse)},
                        {"trans_mean_m", value_or_null(n, s.translation_m.mean)},
                        {"trans_median_m", value_or_null(n, s.translation_m.median)},
                        {"trans_max_m", value_or_null(n, s.translation_m.max)},
                        {"rot_rmse_deg", value_or_null(n, s.rotation_deg.rmse)},
                        {"rot_mean_deg", value_or_null(n, s.rotation_deg.mean)},
                        {"rot_median_deg", value_or_null(n, s.rotation_deg.median)},
                        {"rot_max_deg", value_or_null(n, s.rotation_deg.max)}});
  }
  if (r.kitti) {
    const KittiMetricResult& k = *r.kitti;
    nlohmann::json kj;
    kj["lengths_m"] = k.lengths_m;
    kj["devkit_lengths"] = k.devkit_lengths;
    kj["step"] = k.step;
    kj["count"] = k.count;
    kj["trans_err_percent"] = value_or_null(k.count, k.translation_percent);
    kj["rot_err_deg_per_100m"] = value_or_null(k.count, k.rotation_deg_per_100m);
    kj["per_length"] = nlohmann::json::array();
    for (const KittiLengthError& e : k.per_length) {
      kj["per_length"].push_back({{"length_m", e.length_m},
                                  {"count", e.count},
                                  {"trans_err_percent", value_or_null(e.count, e.translation_percent)},
                                  {"rot_err_deg_per_100m", value_or_null(e.count, e.rotation_deg_per_100m)}});
    }
    j["kitti"] = kj;
  }
  return j;
}

std::string format_report(const EvaluationReport& r) {
  char buf[256];
  std::string out;
  std::snprintf(buf, sizeof(buf),
                "matched: %zu of %zu estimated poses (fraction %.6f; %zu ground-truth poses), max dt %.6f s\n",
                r.matched_count, r.est_count, r.matched_fraction, r.gt_count, static_cast<double>(r.max_dt_ns) * 1e-9);
  out += buf;
  std::snprintf(buf, sizeof(buf), "ground-truth path length: %.6f m\n", r.gt_length_m);
  out += buf;
  out += ate_line("ATE 6-DoF (SE3):", r.ate_se3, false);
  out += ate_line("ATE 7-DoF (Sim3):", r.ate_sim3, true);
  if (r.ate_none) out += ate_line("ATE none:", *r.ate_none, false);
  std::snprintf(buf, sizeof(buf), "RPE (alignment %s, estimate scale %.6f):\n", to_string(r.alignment), r.rpe_scale);
  out += buf;
  for (const RpeSegmentResult& s : r.rpe) {
    if (s.translation_m.count == 0) {
      std::snprintf(buf, sizeof(buf), "RPE %g m: no segments (trajectory shorter)\n", s.length_m);
    } else {
      std::snprintf(buf, sizeof(buf),
                    "RPE %g m: segments %zu  trans rmse %.6f m  mean %.6f m  max %.6f m  rot rmse %.6f deg  mean "
                    "%.6f deg  max %.6f deg\n",
                    s.length_m, s.translation_m.count, s.translation_m.rmse, s.translation_m.mean,
                    s.translation_m.max, s.rotation_deg.rmse, s.rotation_deg.mean, s.rotation_deg.max);
    }
    out += buf;
  }
  if (r.kitti) out += kitti_lines(*r.kitti);
  return out;
}

}  // namespace geoflow
