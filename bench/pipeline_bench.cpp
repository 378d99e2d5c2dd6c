// Pipeline timings on rendered simulator sequences at full resolution: median and 95th
// percentile tracking time per multi-frame for 1 (room-mono), 3 (room-rig3-fisheye) and 5
// (rig5-pinhole) cameras on one core (deterministic mode, one thread; wall time and the tracker
// thread's CPU time, which does not grow with the machine's load), and frames per second of
// the whole run (tracking + local mapping) in deterministic and realtime mode.
// Sequences are read from $GEOFLOW_BENCH_DATA/<preset> (default folder: <build>/bench_data),
// rendered there first when missing; $GEOFLOW_BENCH_SECONDS (default 10) is how many seconds
// of each are run (and rendered).
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/config.h"
#include "io/dataset_reader.h"
#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"
#include "system/rig_defaults.h"
#include "system/system.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

double bench_seconds() {
  const char* s = std::getenv("GEOFLOW_BENCH_SECONDS");
  return s != nullptr && std::atof(s) > 0.0 ? std::atof(s) : 10.0;
}

bool complete(const fs::path& dir) {
  std::ifstream in(dir / "simulation.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line == "complete: true") return true;
  }
  return false;
}

std::string bench_sequence(const std::string& preset) {
  const char* env = std::getenv("GEOFLOW_BENCH_DATA");
  const fs::path root = env != nullptr ? fs::path(env) : fs::path(GEOFLOW_BINARY_DIR) / "bench_data";
  const double seconds = bench_seconds();
  const fs::path dir = root / preset;
  if (complete(dir)) return dir.string();
  fs::create_directories(root);
  SequenceOptions options;
  options.seconds = seconds;
  options.seed = 1;
  std::fprintf(stderr, "pipeline_bench: rendering %s (once) into %s\n", preset.c_str(), dir.string().c_str());
  render_sequence(make_sequence_preset(preset, options), dir.string());
  return dir.string();
}

// configs/sim_<preset with underscores>.yaml
std::string preset_file(const std::string& preset) {
  std::string s = preset;
  for (char& c : s) {
    if (c == '-') c = '_';
  }
  return s + ".yaml";
}

// One whole run over the sequence; counters from the run's statistics.
void run_sequence(benchmark::State& state, const std::string& preset, bool deterministic) {
  const std::string dataset = bench_sequence(preset);
  SystemConfig config = load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/sim_" + preset_file(preset));
  config.run.mode = deterministic ? "deterministic" : "realtime";
  config.run.threads = deterministic ? 1 : 0;
  config.dataset.end_s = bench_seconds();
  // One core: tracker workers (threads = 1 in deterministic mode) and OpenCV's pool alike, so
  // the tracker's thread CPU time is all of its work. -1 restores OpenCV's default.
  cv::setNumThreads(deterministic ? 1 : -1);
  RunStats stats;
  for (auto _ : state) {
    std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, config.reader_options());
    SystemSensors sensors = sensors_from_reader(*reader);
    const SystemConfig adapted = adapt_config_to_rig(config, sensors.rig);
    // Images are decoded before the clock runs: the benchmark times the pipeline, not PNG.
    state.PauseTiming();
    std::vector<MultiFrame> frames;
    MultiFrame f;
    while (reader->next(&f)) frames.push_back(f);
    state.ResumeTiming();
    System system(sensors, adapted);
    for (const MultiFrame& frame : frames) system.process(frame);
    system.finish();
    stats = system.stats();
  }
  const SeriesSummary tracking = stats.stage_ms.at("tracking").summary();
  const SeriesSummary frame = stats.stage_ms.at("frame").summary();
  state.counters["cameras"] = static_cast<double>(stats.camera_names.size());
  state.counters["frames"] = static_cast<double>(stats.frames);
  state.counters["track_median_ms"] = tracking.median;
  state.counters["track_p95_ms"] = tracking.p95;
  const SeriesSummary tracking_cpu = stats.stage_ms.at("tracking_cpu").summary();
  state.counters["track_cpu_median_ms"] = tracking_cpu.median;
  state.counters["track_cpu_p95_ms"] = tracking_cpu.p95;
  state.counters["frame_median_ms"] = frame.median;
  state.counters["frame_p95_ms"] = frame.p95;
  state.counters["local_ba_median_ms"] = stats.stage_ms.at("local_ba").summary().median;
  state.counters["fps"] = stats.frames_per_second();
  state.counters["keyframes"] = static_cast<double>(stats.keyframes);
  state.counters["losses"] = static_cast<double>(stats.tracking_losses);
}

void BM_Pipeline1CameraMono(benchmark::State& state) { run_sequence(state, "room-mono", true); }
void BM_Pipeline3CameraFisheye(benchmark::State& state) { run_sequence(state, "room-rig3-fisheye", true); }
void BM_Pipeline5CameraPinhole(benchmark::State& state) { run_sequence(state, "rig5-pinhole", true); }
void BM_Pipeline3CameraFisheyeRealtime(benchmark::State& state) {
  run_sequence(state, "room-rig3-fisheye", false);
}

BENCHMARK(BM_Pipeline1CameraMono)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Pipeline3CameraFisheye)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Pipeline5CameraPinhole)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Pipeline3CameraFisheyeRealtime)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace geoflow

BENCHMARK_MAIN();
