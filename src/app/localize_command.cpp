// `geoflow localize`: localization-only mode on a saved map (geoflow run --save-map): relocalize
// each frame until a place is verified, then track on the map; trajectory in the map frame and
// relocalization statistics (docs/localize.md).
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>
#include <opencv2/core.hpp>
#include <limits>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/dataset_setup.h"
#include "app/default_vocabulary.h"
#include "app/map_vocabulary_choice.h"
#include "app/output_paths.h"
#include "common/error.h"
#include "eval/evaluation.h"
#include "features/orb/orb_frontend.h"
#include "features/orb/vocabulary_io.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "map/map_io.h"
#include "system/frontend_options.h"
#include "system/localizer.h"
#include "system/progress_reporter.h"
#include "system/rig_defaults.h"
#include "system/system.h"

namespace geoflow::app {
namespace {

struct LocalizeArguments {
  std::string map;
  std::string dataset;
  std::string format;
  std::string calib;
  std::string config;
  std::string vocabulary;
  std::string out;
  std::string stats;
  std::string retrieval = "unified";
  std::string map_trajectory;  // the mapping run's trajectory (map frame) ...
  std::string map_dataset;     // ... and its dataset with ground truth
  bool deterministic = false;
  bool no_imu = false;
  long long max_frames = 0;
  bool quiet = false;
  bool verbose = false;
};

LocalizerOptions localizer_options(const SystemConfig& config, const std::string& retrieval,
                                   bool deterministic) {
  LocalizerOptions o;
  // A wall-clock cap would make the result depend on the machine's load.
  if (deterministic) o.ba.max_solver_time_s = std::numeric_limits<double>::max();
  o.relocalization = relocalizer_options_from_config(config, deterministic);
  // --retrieval, not loop.retrieval, picks the place vector here.
  o.relocalization.retrieval = retrieval == "reference_camera" ? PlaceRetrieval::kReferenceCamera
                                                                : PlaceRetrieval::kUnified;
  o.search_radius_px = config.tracking.search_radius_px;
  o.wide_search_radius_px = 2.0 * config.tracking.search_radius_px;
  o.min_tracked_inliers = config.tracking.min_tracked_total;
  o.use_imu = config.imu.use_imu;
  o.gravity_magnitude = config.imu.gravity_magnitude;
  return o;
}

void run_localize(const LocalizeArguments& args) {
  if (args.verbose) spdlog::set_level(spdlog::level::debug);
  if (args.max_frames < 0) throw Error("localize: --max-frames must be >= 0");
  ConfiguredDataset setup = open_configured_dataset(
      {args.dataset, args.format, args.calib, args.config}, [&args](SystemConfig* config) {
        if (args.no_imu) config->imu.use_imu = false;
        if (args.map_trajectory.empty() != args.map_dataset.empty()) {
          throw Error("localize: --map-trajectory and --map-dataset go together");
        }
        // Everything runs on this thread; one OpenCV thread too makes repeated runs bit-identical.
        if (args.deterministic) cv::setNumThreads(1);
      });
  const SystemConfig& config = setup.config;
  if (args.vocabulary == kNoVocabulary) {
    throw Error("localize needs a vocabulary to relocalize into the map: --vocabulary none asks for none");
  }
  DatasetReader* reader = setup.reader.get();
  const SystemSensors& sensors = setup.sensors;
  if (config.features.frontend != "orb") {
    throw Error("localize: features.frontend '" + config.features.frontend + "' is not available (only orb)");
  }

  check_output_paths({{"--out", args.out}, {"--stats", args.stats}},
                     {{"--map", args.map},
                      {"--calib", args.calib},
                      {"--config", args.config},
                      {"--vocabulary", args.vocabulary},
                      {"loop.vocabulary", config.loop.vocabulary == kNoVocabulary ? std::string() : config.loop.vocabulary},
                      {"--map-trajectory", args.map_trajectory}},
                     {{"--dataset", args.dataset}, {"--map-dataset", args.map_dataset}});
  // The map must have been built with this rig (load_map compares the calibration fingerprints).
  LoadedMap file = load_map_with_vocabulary(args.map, sensors.rig);
  std::unique_ptr<Map> map = std::move(file.map);
  if (map->num_keyframes() == 0) throw InputError(args.map, "the map has no keyframes");
  // The flag's vocabulary, else the map's own, else the config's.
  const ChosenVocabulary chosen =
      vocabulary_for_map(args.map, file.vocabulary, args.vocabulary, config.loop.vocabulary, default_vocabulary_path());
  if (!chosen.vocabulary) throw Error("localize needs a vocabulary to relocalize into the map: " + chosen.reason);
  std::fprintf(stderr, "localize: %s\n", chosen.reason.c_str());
  const Vocabulary& vocabulary = *chosen.vocabulary;
  const LocalizerOptions options = localizer_options(config, args.retrieval, args.deterministic);
  const int levels_up = relocalizer_levels_up(options.relocalization, vocabulary);
  compute_place_descriptors(map.get(), vocabulary, levels_up);

  const OrbFrontend frontend(orb_options_from_config(config.features));
  Localizer localizer(*map, sensors.rig, frontend, vocabulary, options, config.imu.apply_overrides(sensors.imu_noise));

  const std::size_t total = frames_to_run(*reader, args.max_frames, args.dataset);
  std::fprintf(stderr, "localize: map %s (%zu keyframes, %zu points%s), dataset %s (%zu cameras, %zu frames), %s retrieval\n",
               args.map.c_str(), map->num_keyframes(), map->num_points(),
               localizer.map_is_inertial() ? ", gravity-aligned" : "", args.dataset.c_str(), sensors.rig.size(),
               total, args.retrieval.c_str());

  ProgressReporter progress(total, args.quiet ? ProgressReporter::Style::kSilent : ProgressReporter::style_for(stderr));
  MultiFrame frame;
  std::size_t done = 0;
  std::string status = "relocalizing";
  while (done < total && reader->next(&frame)) {
    if (frame.images.size() > sensors.rig.size()) frame.images.resize(sensors.rig.size());
    const LocalizedFrame f = localizer.process(frame);
    if (f.status != status) {
      spdlog::debug("localize: frame {}: {} ({} inliers)", f.index, f.status, f.inliers);
      status = f.status;
    }
    ++done;
    if (progress.due(done)) {
      ProgressSnapshot p;
      p.frame = done;
      p.status = f.status;
      p.keyframes = map->num_keyframes();
      p.points = map->num_points();
      p.losses = localizer.stats().tracking_losses;
      progress.update(p);
    }
  }
  {
    ProgressSnapshot p;
    p.frame = done;
    p.status = status;
    progress.finish(p);
  }

  const Trajectory& trajectory = localizer.trajectory();
  write_tum_trajectory(args.out, trajectory);
  const LocalizationStats stats = localizer.stats();
  nlohmann::json json = to_json(stats);
  json["map"] = args.map;
  json["dataset"] = args.dataset;
  json["trajectory_file"] = args.out;
  json["trajectory_poses"] = trajectory.size();
  json["config"] = args.config;
  std::printf("%s", format_localization_summary(stats).c_str());
  // Against the ground truth after alignment (the map frame is not the ground truth's in
  // general; docs/localize.md says how to score it in the map frame).
  if (reader->has_ground_truth() && trajectory.size() >= 3) {
    try {
      const EvaluationReport report = evaluate_trajectory(trajectory, reader->ground_truth());
      std::printf("ATE 6-DoF %.4f m, 7-DoF %.4f m (aligned), %zu of %zu poses matched\n",
                  report.ate_se3.translation_m.rmse, report.ate_sim3.translation_m.rmse, report.matched_count,
                  report.est_count);
      json["ate_se3_rmse_m"] = report.ate_se3.translation_m.rmse;
      json["ate_sim3_rmse_m"] = report.ate_sim3.translation_m.rmse;
    } catch (const Error& e) {
      std::printf("ATE: not computed (%s)\n", e.what());
    }
  }
  if (!args.map_trajectory.empty() && trajectory.size() >= 3 && reader->has_ground_truth()) {
    // The map frame in the ground truth's: the se3 alignment of the mapping run's trajectory to
    // its own ground truth (both sessions share the world frame), applied without re-fitting.
    const std::string format = detect_format(args.map_dataset);
    const std::unique_ptr<DatasetReader> mapped = open_dataset(format, args.map_dataset, config.reader_options());
    if (!mapped->has_ground_truth()) throw InputError(args.map_dataset, "has no ground truth to align the map with");
    const EvaluationReport alignment =
        evaluate_trajectory(read_tum_trajectory(args.map_trajectory), mapped->ground_truth());
    const SE3 T_gt_map = alignment.ate_se3.S_gt_est.T_target_source;
    Trajectory in_gt = trajectory;
    for (StampedPose& p : in_gt) p.T_w_b = T_gt_map * p.T_w_b;
    EvaluationOptions none;
    none.alignment = AlignmentMode::kNone;
    const EvaluationReport report = evaluate_trajectory(in_gt, reader->ground_truth(), none);
    std::printf("ATE 6-DoF %.4f m in the map frame (map aligned to the ground truth by the mapping run, ATE %.4f m)\n",
                report.ate_none->translation_m.rmse, alignment.ate_se3.translation_m.rmse);
    json["ate_map_frame_rmse_m"] = report.ate_none->translation_m.rmse;
    json["map_alignment_ate_se3_rmse_m"] = alignment.ate_se3.translation_m.rmse;
  }
  std::printf("trajectory: %s (%zu poses, body frame, map coordinates)\n", args.out.c_str(), trajectory.size());
  if (!args.stats.empty()) {
    write_text_file(args.stats, json.dump(2) + "\n");
    std::printf("stats: %s\n", args.stats.c_str());
  }
  std::fflush(stdout);
}

}  // namespace

void add_localize_command(CLI::App& app) {
  auto args = std::make_shared<LocalizeArguments>();
  CLI::App* cmd = app.add_subcommand(
      "localize", "Localize a dataset in a saved map (geoflow run --save-map): relocalization, then tracking on the map");
  cmd->add_option("--map", args->map, "map file written by geoflow run --save-map")->required();
  cmd->add_option("--dataset", args->dataset, "dataset folder (same rig as the map)")->required();
  cmd->add_option("--format", args->format, "euroc | tum | kitti (default: the config's, else detected from the folder)")
      ->check(CLI::IsMember({"euroc", "tum", "kitti"}));
  cmd->add_option("--calib", args->calib, "Kalibr camchain.yaml replacing the dataset's calibration");
  cmd->add_option("--config", args->config, "YAML configuration (configs/*.yaml)");
  cmd->add_option("--vocabulary", args->vocabulary,
                  "ORB vocabulary (geoflow vocab train; text or binary; default: loop.vocabulary, else the one the "
                  "build trained)");
  cmd->add_option("--out", args->out, "trajectory output, TUM format, body frame in map coordinates")->required();
  cmd->add_option("--stats", args->stats, "write relocalization and tracking statistics as JSON");
  cmd->add_option("--retrieval", args->retrieval,
                  "place query: unified (all cameras, the paper) | reference_camera (camera 0 alone)")
      ->check(CLI::IsMember({"unified", "reference_camera"}))
      ->capture_default_str();
  cmd->add_option("--map-trajectory", args->map_trajectory,
                  "with --map-dataset: the mapping run's trajectory, to score in the ground truth's frame");
  cmd->add_option("--map-dataset", args->map_dataset, "the dataset the map was built from (its ground truth)");
  cmd->add_flag("--deterministic", args->deterministic, "one OpenCV thread: bit-identical results run after run");
  cmd->add_flag("--no-imu", args->no_imu, "constant-velocity prediction even when the dataset has an IMU");
  cmd->add_option("--max-frames", args->max_frames, "stop after this many multi-frames (0 = all)")
      ->capture_default_str()
      ->check(frame_count_validator());
  cmd->add_flag("--quiet", args->quiet, "no progress output");
  cmd->add_flag("--verbose", args->verbose, "debug messages");
  cmd->callback([args]() { run_localize(*args); });
}

}  // namespace geoflow::app
