// Runs the whole System over a dataset folder the way `geoflow run` does (config file, defaults
// derived from the rig, every frame) and scores the trajectory against the dataset's ground truth.
#pragma once

#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "common/error.h"
#include "eval/evaluation.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "system/rig_defaults.h"
#include "system/run_stats.h"
#include "system/system.h"

namespace geoflow::test {

struct PipelineRun {
  Trajectory trajectory;  // body frame
  RunStats stats;
  std::optional<EvaluationReport> report;  // against the ground truth, when it matched
  std::string mode;
};

struct PipelineRunOptions {
  std::string config_file;  // relative to configs/; "" = defaults
  std::string format = "euroc";
  bool deterministic = true;
  bool use_imu = true;
  std::size_t max_frames = 0;  // 0 = all
  std::string vocabulary;      // loop.vocabulary (loop closure runs where the config enables it)
  // Applied to every frame before the system sees it (e.g. to black out cameras).
  std::function<void(MultiFrame*)> modify_frame;
};

// The vocabulary the build trains from Debian's photographs (src/app/CMakeLists.txt), or "" where
// the build has none (GEOFLOW_DEFAULT_VOCABULARY off, or no network when it was made).
inline std::string default_vocabulary_file() {
  const std::string path = GEOFLOW_DEFAULT_VOCABULARY_FILE;
  std::ifstream in(path);
  return in ? path : std::string();
}

inline PipelineRun run_pipeline(const std::string& dataset, const PipelineRunOptions& options) {
  SystemConfig config = options.config_file.empty()
                            ? default_system_config()
                            : load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/" + options.config_file);
  config.dataset.format = options.format;
  config.run.mode = options.deterministic ? "deterministic" : "realtime";
  if (!options.use_imu) config.imu.use_imu = false;
  if (!options.vocabulary.empty()) config.loop.vocabulary = options.vocabulary;
  std::unique_ptr<DatasetReader> reader = open_dataset(config.dataset.format, dataset, config.reader_options());
  SystemSensors sensors = sensors_from_reader(*reader);
  sensors.rig = first_cameras(sensors.rig, config.dataset.camera_count);
  config = adapt_config_to_rig(config, sensors.rig);
  System system(sensors, config);
  MultiFrame frame;
  std::size_t n = 0;
  while ((options.max_frames == 0 || n < options.max_frames) && reader->next(&frame)) {
    frame.images.resize(sensors.rig.size());
    if (!frame.depth.empty()) frame.depth.resize(sensors.rig.size());
    if (options.modify_frame) options.modify_frame(&frame);
    system.process(frame);
    ++n;
  }
  system.finish();
  PipelineRun run;
  run.trajectory = system.body_trajectory();
  run.stats = system.stats();
  run.mode = system.setup().mode_name();
  if (reader->has_ground_truth() && run.trajectory.size() >= 3) {
    try {
      run.report = evaluate_trajectory(run.trajectory, reader->ground_truth());
    } catch (const Error&) {
    }
  }
  return run;
}

// One line for test logs: mode, poses, ATE, scale, losses, keyframes, ms per frame.
inline std::string describe_run(const PipelineRun& run) {
  char buffer[512];
  const SeriesSummary frame = run.stats.stage_ms.count("frame") ? run.stats.stage_ms.at("frame").summary() : SeriesSummary();
  std::snprintf(buffer, sizeof(buffer),
                "%s: %zu poses of %zu frames, ATE se3 %.4f m sim3 %.4f m scale %.4f, losses %zu, maps %zu, "
                "keyframes %zu, points %zu, ms/frame median %.1f p95 %.1f",
                run.mode.c_str(), run.trajectory.size(), run.stats.frames,
                run.report ? run.report->ate_se3.translation_m.rmse : -1.0,
                run.report ? run.report->ate_sim3.translation_m.rmse : -1.0,
                run.report ? run.report->ate_sim3.S_gt_est.scale : 0.0, run.stats.tracking_losses, run.stats.maps,
                run.stats.keyframes, run.stats.points, frame.median, frame.p95);
  return buffer;
}

}  // namespace geoflow::test
