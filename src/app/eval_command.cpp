// `geoflow eval`: ATE (SE3 and Sim3, optionally unaligned), RPE and (for KITTI ground truth) the
// KITTI metric of an estimated trajectory, as readable text or JSON (keys in docs/eval.md).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/dataset_setup.h"
#include "app/output_paths.h"
#include "common/error.h"
#include "eval/evaluation.h"
#include "io/kitti_files.h"
#include "io/trajectory.h"

namespace geoflow::app {
namespace {

struct EvalArguments {
  std::string est_path;
  std::string gt_path;
  std::string align = "se3";
  double max_dt_s = 0.01;
  bool json = false;
  std::string json_out;
  std::vector<double> rpe_lengths_m = {1.0, 2.0, 5.0, 10.0};
  std::string gt_times;  // KITTI poses: the sequence's times.txt ("" = located beside the poses)
  bool kitti_metric = false;
};

// A KITTI poses file has no stamps: they come from --gt-times or the official layout's
// sequences/NN/times.txt beside poses/NN.txt.
Trajectory read_kitti_ground_truth(const EvalArguments& args, std::string* times_path) {
  *times_path = args.gt_times.empty() ? kitti_times_for_poses(args.gt_path) : args.gt_times;
  if (times_path->empty()) {
    throw InputError(args.gt_path,
                     "is a KITTI poses file (12 numbers per line, no timestamps) but no times.txt was found at "
                     "../sequences/NN/times.txt beside it; give the sequence's times.txt with --gt-times");
  }
  return read_kitti_trajectory(args.gt_path, *times_path);
}

void run_eval(const EvalArguments& args) {
  EvaluationOptions options;
  options.alignment = parse_alignment_mode(args.align);
  if (!std::isfinite(args.max_dt_s) || args.max_dt_s < 0.0 || args.max_dt_s > 1e6) {
    throw Error("--max-dt must be a non-negative number of seconds, got " + std::to_string(args.max_dt_s));
  }
  options.max_dt_ns = std::llround(args.max_dt_s * 1e9);
  options.rpe_lengths_m = args.rpe_lengths_m;

  check_output_paths({{"--json-out", args.json_out}},
                     {{"--est", args.est_path}, {"--gt", args.gt_path}, {"--gt-times", args.gt_times}}, {});
  if (looks_like_kitti_poses(args.est_path)) {
    throw InputError(args.est_path, "looks like a KITTI poses file (12 numbers per line); the estimate must be "
                                    "TUM (t tx ty tz qx qy qz qw) or EuRoC CSV, as geoflow run writes it");
  }
  const Trajectory est = read_trajectory(args.est_path);
  const bool kitti_gt = looks_like_kitti_poses(args.gt_path);
  if (!kitti_gt && !args.gt_times.empty()) {
    throw InputError(args.gt_path, "--gt-times is for KITTI poses files (12 numbers per line); this one has stamps");
  }
  std::string gt_times;
  const Trajectory gt = kitti_gt ? read_kitti_ground_truth(args, &gt_times) : read_trajectory(args.gt_path);
  options.kitti_metric = kitti_gt || args.kitti_metric;
  const EvaluationReport report = evaluate_trajectory(est, gt, options);
  nlohmann::json j = to_json(report);
  j["est_file"] = args.est_path;
  j["gt_file"] = args.gt_path;
  j["gt_format"] = kitti_gt ? "kitti" : "stamped";
  if (kitti_gt) j["gt_times_file"] = gt_times;

  if (!args.json_out.empty()) {
    write_text_file(args.json_out, j.dump(2) + "\n");
  }
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("estimate: %s\nground truth: %s\n", args.est_path.c_str(), args.gt_path.c_str());
    if (kitti_gt) std::printf("ground-truth times: %s (KITTI poses file)\n", gt_times.c_str());
    std::printf("%s", format_report(report).c_str());
  }
  std::fflush(stdout);
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArguments>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Evaluate a trajectory against ground truth: ATE after SE3 and Sim3 alignment, RPE, matching");
  cmd->add_option("--est", args->est_path, "estimated trajectory (TUM, or EuRoC ground-truth CSV)")->required();
  cmd->add_option("--gt", args->gt_path,
                  "ground truth (TUM, EuRoC state_groundtruth_estimate0/data.csv, or KITTI poses/NN.txt)")
      ->required();
  cmd->add_option("--gt-times", args->gt_times,
                  "KITTI ground truth: the sequence's times.txt (default: ../sequences/NN/times.txt beside poses/NN.txt)");
  cmd->add_flag("--kitti-metric", args->kitti_metric,
                "also report KITTI's metric (translational %, rotational deg/100 m) for other ground truth");
  cmd->add_option("--align", args->align,
                  "primary alignment: se3, sim3 or none (none adds the unaligned ATE; sim3 scales the "
                  "estimate for RPE). SE3 and Sim3 ATE are always reported")
      ->capture_default_str();
  cmd->add_option("--max-dt", args->max_dt_s, "largest timestamp difference for a match, seconds")
      ->capture_default_str();
  cmd->add_option("--rpe-lengths", args->rpe_lengths_m, "RPE segment lengths in metres, comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "print the JSON report to stdout instead of text");
  cmd->add_option("--json-out", args->json_out, "also write the JSON report to this file");
  cmd->callback([args]() { run_eval(*args); });
}

}  // namespace geoflow::app
