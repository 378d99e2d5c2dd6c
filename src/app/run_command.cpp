// `geoflow run`: the whole pipeline over a recorded dataset (EuRoC ASL folders with 1-N cameras or
// TUM RGB-D) with a progress bar, a TUM trajectory, a stats JSON and a summary (docs/run.md).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.h"
#include "app/dataset_setup.h"
#include "app/default_vocabulary.h"
#include "app/map_vocabulary_choice.h"
#include "app/output_paths.h"
#include "common/error.h"
#include "eval/evaluation.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/prefetching_reader.h"
#include "io/trajectory.h"
#include "map/map_io.h"
#include "system/progress_reporter.h"
#include "system/rig_defaults.h"
#include "system/system.h"

namespace geoflow::app {
namespace {

// Frames decoded ahead of the tracker: enough to cover a keyframe's wait for local BA, few
// enough for memory (a three-camera full-resolution frame is ~4 MB).
constexpr std::size_t kPrefetchFrames = 4;

struct RunArguments {
  std::string dataset;
  std::string format;  // "" = the config's when it sets one, else detected from the folder
  std::string calib;
  std::string config;
  std::string out;
  std::string stats;
  std::string save_map;
  std::string load_map;    // a saved map to continue (relocalize into, extend, merge with)
  std::string vocabulary;  // replaces loop.vocabulary
  int relocalization_patience = SessionOptions().relocalization_patience_frames;
  bool deterministic = false;
  bool pace = false;
  int pace_queue = 3;  // frames a live driver holds for a busy consumer
  bool no_imu = false;
  long long max_frames = 0;
  bool quiet = false;
  bool print_config = false;
  bool verbose = false;
};

void run_pipeline(const RunArguments& args) {
  if (args.out.empty()) throw Error("run: --out is required");
  if (args.verbose) spdlog::set_level(spdlog::level::debug);
  if (args.max_frames < 0) throw Error("run: --max-frames must be >= 0");

  std::string vocabulary_reason;
  std::string config_vocabulary;  // loop.vocabulary as the config gave it
  ConfiguredDataset setup = open_configured_dataset(
      {args.dataset, args.format, args.calib, args.config},
      [&args, &vocabulary_reason, &config_vocabulary](SystemConfig* config) {
        // Realtime unless asked otherwise: --deterministic, or run.mode in the config file.
        if (args.deterministic) {
          config->run.mode = "deterministic";
        } else if (!config_sets(*config, "run.mode")) {
          config->run.mode = "realtime";
        }
        if (args.no_imu) config->imu.use_imu = false;
        config_vocabulary = config->loop.vocabulary;
        const VocabularyChoice vocabulary =
            choose_vocabulary(args.vocabulary, config->loop.vocabulary, default_vocabulary_path());
        config->loop.vocabulary = vocabulary.path;
        vocabulary_reason = vocabulary.reason;
        if (args.pace && config->run.mode == "deterministic") {
          throw Error("run: --pace feeds frames at the sensor rate to the realtime threads; it does not go with deterministic mode");
        }
      });
  const SystemConfig& config = setup.config;
  // Images are decoded a few frames ahead on a thread of their own (same frames, same order).
  setup.reader = std::make_unique<PrefetchingReader>(std::move(setup.reader), kPrefetchFrames);
  DatasetReader* reader = setup.reader.get();
  const SystemSensors& sensors = setup.sensors;
  const std::vector<std::string>& notes = setup.notes;
  const std::size_t total = frames_to_run(*reader, args.max_frames, args.dataset);
  // Before the first frame: a bad output path is reported now, not after the whole run.
  check_output_paths({{"--out", args.out}, {"--stats", args.stats}, {"--save-map", args.save_map}},
                     {{"--calib", args.calib},
                      {"--config", args.config},
                      {"--load-map", args.load_map},
                      {"--vocabulary", config.loop.vocabulary}},
                     {{"--dataset", args.dataset}});

  std::unique_ptr<Map> loaded;
  SessionOptions sessions;
  sessions.relocalization_patience_frames = args.relocalization_patience;
  if (!args.load_map.empty()) {
    // The map must have been built with this rig (load_map compares the calibration fingerprints).
    LoadedMap file = load_map_with_vocabulary(args.load_map, sensors.rig);
    loaded = std::move(file.map);
    if (loaded->num_keyframes() == 0) throw InputError(args.load_map, "the map has no keyframes");
    // Relocalizing into the map needs a vocabulary: the flag's, else the map's own, else the config's.
    const ChosenVocabulary chosen = vocabulary_for_map(args.load_map, file.vocabulary, args.vocabulary,
                                                       config_vocabulary, default_vocabulary_path());
    if (!chosen.vocabulary) {
      throw Error("run: --load-map " + args.load_map + " needs a vocabulary to relocalize into the map: " +
                  chosen.reason + " (docs/vocabulary.md)");
    }
    sessions.vocabulary = chosen.vocabulary;
    vocabulary_reason = chosen.reason;
    std::fprintf(stderr, "run: continuing map %s (%zu keyframes, %zu points)\n", args.load_map.c_str(),
                 loaded->num_keyframes(), loaded->num_points());
  }
  const std::unique_ptr<System> owned = loaded ? std::make_unique<System>(sensors, config, std::move(loaded), sessions)
                                                : std::make_unique<System>(sensors, config, sessions);
  System& system = *owned;
  std::fprintf(stderr, "run: %s (%s), %zu camera(s), %zu frames, mode %s, %s\n", args.dataset.c_str(),
               config.dataset.format.c_str(), sensors.rig.size(), total, system.setup().mode_name().c_str(),
               config.run.mode.c_str());
  if (!args.config.empty()) std::fprintf(stderr, "run: config %s\n", args.config.c_str());
  std::fprintf(stderr, "run: %s\n", vocabulary_reason.c_str());
  for (const std::string& note : notes) std::fprintf(stderr, "run: derived from the calibration: %s\n", note.c_str());
  if (args.print_config) std::fprintf(stderr, "%s", config.describe().c_str());

  ProgressReporter progress(total, args.quiet ? ProgressReporter::Style::kSilent : ProgressReporter::style_for(stderr));
  MultiFrame frame;
  std::size_t done = 0;
  // --pace: each frame is handed over no earlier than its timestamp after the first frame, as a
  // live rig would deliver it. A live rig does not wait for the tracker either: its driver
  // holds --pace-queue frames, so a frame is dropped when the one that many frames after it is
  // already due; its IMU samples are carried on to the next frame, and the stats count it
  // (frames_dropped).
  const auto wall_start = std::chrono::steady_clock::now();
  std::optional<int64_t> first_t_ns, last_t_ns;
  std::size_t dropped = 0;
  ImuSamples carried_imu;
  while (done < total && reader->next(&frame)) {
    if (args.pace) {
      if (!first_t_ns) first_t_ns = frame.t_ns;
      const auto due = wall_start + std::chrono::nanoseconds(frame.t_ns - *first_t_ns);
      const int64_t period_ns = last_t_ns ? frame.t_ns - *last_t_ns : 0;
      last_t_ns = frame.t_ns;
      if (!carried_imu.empty()) {
        frame.imu.insert(frame.imu.begin(), carried_imu.begin(), carried_imu.end());
        carried_imu.clear();
      }
      if (period_ns > 0 && done + 1 < total &&
          std::chrono::steady_clock::now() >= due + std::chrono::nanoseconds(period_ns * args.pace_queue)) {
        carried_imu = std::move(frame.imu);
        frame.imu.clear();
        ++dropped;
        ++done;
        continue;
      }
      std::this_thread::sleep_until(due);
    }
    // Drop the cameras the configuration leaves out (camera_count).
    if (frame.images.size() > sensors.rig.size()) frame.images.resize(sensors.rig.size());
    if (frame.depth.size() > sensors.rig.size()) frame.depth.resize(sensors.rig.size());
    system.process(frame);
    ++done;
    if (progress.due(done)) progress.update(system.progress());
  }
  system.finish();
  progress.finish(system.progress());

  // Every output is attempted even when one fails (a failed map does not lose the trajectory);
  // the failures are reported together at the end.
  std::vector<std::string> failures;
  auto attempt = [&failures](const std::function<void()>& write) {
    try {
      write();
      return true;
    } catch (const Error& e) {
      failures.push_back(e.what());
      return false;
    }
  };
  Trajectory trajectory;
  const bool trajectory_written = attempt([&] {
    trajectory = system.trajectory();
    write_tum_trajectory(args.out, trajectory);
  });
  const RunStats stats = system.stats();
  nlohmann::json json = to_json(stats);
  json["dataset"] = args.dataset;
  json["format"] = config.dataset.format;
  json["trajectory_file"] = trajectory_written ? args.out : "";
  json["trajectory_poses"] = trajectory.size();
  std::size_t coasted = 0;
  for (const StampedPose& p : trajectory) coasted += p.coasted ? 1 : 0;
  json["trajectory_coasted_poses"] = coasted;
  json["config"] = args.config;
  json["frames_dropped"] = dropped;

  std::printf("%s", format_summary(stats).c_str());
  if (dropped > 0) {
    std::printf("paced: %zu of %zu frames dropped (the tracker was still busy when %d more were due)\n", dropped,
                done, args.pace_queue);
  }
  // Against the dataset's ground truth (body poses) when there is one.
  if (reader->has_ground_truth() && config.output.trajectory_frame == "body" && trajectory.size() >= 3) {
    try {
      const EvaluationReport report = evaluate_trajectory(trajectory, reader->ground_truth());
      std::printf("ATE 6-DoF %.4f m, 7-DoF %.4f m (scale %.4f), %zu of %zu poses matched\n", report.ate_se3.translation_m.rmse,
                  report.ate_sim3.translation_m.rmse, report.ate_sim3.S_gt_est.scale, report.matched_count,
                  report.est_count);
      json["ate_se3_rmse_m"] = report.ate_se3.translation_m.rmse;
      json["ate_sim3_rmse_m"] = report.ate_sim3.translation_m.rmse;
      json["ate_sim3_scale"] = report.ate_sim3.S_gt_est.scale;
    } catch (const Error& e) {
      std::printf("ATE: not computed (%s)\n", e.what());
    }
  }
  if (trajectory_written) {
    std::printf("trajectory: %s (%zu poses, %s frame%s)\n", args.out.c_str(), trajectory.size(),
                config.output.trajectory_frame.c_str(),
                coasted > 0 ? (", " + std::to_string(coasted) + " coasted, marked '# coasted'").c_str() : "");
  }
  if (!args.stats.empty() && attempt([&] { write_text_file(args.stats, json.dump(2) + "\n"); })) {
    std::printf("stats: %s\n", args.stats.c_str());
  }
  if (!args.save_map.empty()) {
    const Map& map = system.current_map();
    // The map being built at the end; when the run ends in several maps (a loss never rejoined,
    // or a session that never met the loaded map) its frame is not the trajectory's.
    if (system.num_maps() > 1) {
      std::fprintf(stderr, "run: warning: the run ended in %zu maps (never merged), %s holds the last one only\n",
                   system.num_maps(), args.save_map.c_str());
    }
    if (map.num_keyframes() == 0) {
      // localize and --load-map refuse such a file: writing it would only hide the failure.
      failures.push_back("--save-map " + args.save_map +
                         " not written: the map has no keyframes (tracking never initialised)");
    } else if (attempt([&] {
                 if (system.adapt_vocabulary_to_map()) {
                   std::printf("run: vocabulary retrained on the map's %zu keyframes for %s (loop.adapt_vocabulary)\n",
                               map.num_keyframes(), args.save_map.c_str());
                 }
                 save_map(args.save_map, map, sensors.rig,
                          map_vocabulary_to_save(system.vocabulary(), default_vocabulary_path()));
               })) {
      std::printf("map: %s (%zu keyframes, %zu points)\n", args.save_map.c_str(), map.num_keyframes(),
                  map.num_points());
    }
  }
  std::fflush(stdout);
  if (!failures.empty()) {
    std::string message = failures.front();
    for (std::size_t k = 1; k < failures.size(); ++k) message += "; " + failures[k];
    throw Error("run: " + message);
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArguments>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run visual-inertial SLAM on a dataset (EuRoC ASL with 1-N cameras, TUM RGB-D) and write the trajectory");
  cmd->add_option("--dataset", args->dataset, "dataset folder")->required();
  cmd->add_option("--format", args->format, "euroc | tum | kitti (default: the config's, else detected from the folder)")
      ->check(CLI::IsMember({"euroc", "tum", "kitti"}));
  cmd->add_option("--calib", args->calib, "Kalibr camchain.yaml replacing the dataset's calibration");
  cmd->add_option("--config", args->config,
                  "YAML configuration (configs/*.yaml); without one, defaults scaled to the calibration");
  cmd->add_option("--out", args->out, "trajectory output, TUM format (body frame unless output.trajectory_frame)")
      ->required();
  cmd->add_option("--stats", args->stats, "write timing and tracking statistics as JSON (docs/run.md)");
  cmd->add_option("--save-map", args->save_map,
                  "after the run, save the (last) map with the rig for geoflow localize (docs/localize.md)");
  cmd->add_option("--load-map", args->load_map,
                  "continue a saved map: relocalize into it, extend it, or map on its own and merge once it is "
                  "recognised; the trajectory is in its frame (docs/multi_session.md; needs a vocabulary)");
  cmd->add_option("--vocabulary", args->vocabulary,
                  "place-recognition vocabulary (replaces loop.vocabulary; default: the one the build trained; "
                  "'none': no vocabulary): relocalization, loop closure, merging");
  cmd->add_option("--relocalization-patience", args->relocalization_patience,
                  "frames with features that may fail to relocalize (after a loss, or into --load-map) before a new "
                  "map starts; 0: map at once and merge once recognised")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--deterministic", args->deterministic,
                "run every stage in turn on this thread: bit-identical results run after run");
  cmd->add_flag("--pace", args->pace,
                "realtime mode: hand frames over at the sensor's rate (their timestamps), as a live rig would");
  cmd->add_option("--pace-queue", args->pace_queue,
                  "--pace: frames the live source holds while the tracker is busy; a frame is dropped when this "
                  "many after it are due")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--no-imu", args->no_imu, "visual-only even when the dataset has an IMU");
  cmd->add_option("--max-frames", args->max_frames, "stop after this many multi-frames (0 = all)")
      ->capture_default_str()
      ->check(frame_count_validator());
  cmd->add_flag("--quiet", args->quiet, "no progress output");
  cmd->add_flag("--print-config", args->print_config, "print the effective configuration");
  cmd->add_flag("--verbose", args->verbose, "debug messages of the pipeline stages");
  cmd->callback([args]() { run_pipeline(*args); });
}

}  // namespace geoflow::app
