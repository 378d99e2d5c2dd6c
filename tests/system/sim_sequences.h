// Simulator sequences for the end-to-end tests, rendered once with the sim library and cached
// under GEOFLOW_BINARY_DIR/test_data/system so that reruns skip the rendering.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"

namespace geoflow::test {

struct SimSequenceRequest {
  std::string preset;
  double seconds = 10.0;
  uint64_t seed = 1;
  double image_scale = 0.5;  // reduced resolution keeps rendering and tracking fast
};

namespace sim_cache_detail {

namespace fs = std::filesystem;

inline bool complete(const fs::path& dir) {
  std::ifstream in(dir / "simulation.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line == "complete: true") return true;
  }
  return false;
}

}  // namespace sim_cache_detail

// Folder of the rendered sequence (EuRoC layout, plus TUM files for room-rgbd). Renders it when
// the cache has no complete copy; safe when several test processes ask at once (each renders
// into its own folder and renames it into place).
inline std::string sim_sequence(const SimSequenceRequest& request) {
  namespace fs = std::filesystem;
  using sim_cache_detail::complete;
  std::ostringstream name;
  name << request.preset << "_" << request.seconds << "s_seed" << request.seed << "_x" << request.image_scale;
  const fs::path root = fs::path(GEOFLOW_BINARY_DIR) / "test_data" / "system";
  const fs::path dir = root / name.str();
  if (complete(dir)) return dir.string();

  fs::create_directories(root);
  const fs::path tmp = root / (name.str() + ".tmp" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  SequenceOptions options;
  options.seconds = request.seconds;
  options.seed = request.seed;
  options.image_scale = request.image_scale;
  const SequenceSpec spec = make_sequence_preset(request.preset, options);
  RenderSequenceOptions render;
  render.threads = 2;
  std::fprintf(stderr, "rendering %s into the test cache (once)\n", name.str().c_str());
  render_sequence(spec, tmp.string(), render);
  if (complete(dir)) {  // another process finished first
    fs::remove_all(tmp, ec);
    return dir.string();
  }
  fs::remove_all(dir, ec);  // an incomplete earlier attempt
  fs::rename(tmp, dir, ec);
  if (ec && !complete(dir)) throw std::runtime_error("cannot move " + tmp.string() + " to " + dir.string());
  fs::remove_all(tmp, ec);
  return dir.string();
}

// The system tests' usual sequence: seed 1 at half resolution.
inline std::string half_resolution_sequence(const std::string& preset, double seconds) {
  SimSequenceRequest request;
  request.preset = preset;
  request.seconds = seconds;
  request.seed = 1;
  request.image_scale = 0.5;
  return sim_sequence(request);
}

}  // namespace geoflow::test
