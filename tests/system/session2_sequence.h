// Session 2 of a simulator preset (same world and seed, another trajectory and light, one hour
// later; half resolution), rendered once into GEOFLOW_BINARY_DIR/test_data/system.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"
#include "system/sim_sequences.h"

namespace geoflow::test {

inline std::string session2_sequence(const std::string& preset, double seconds) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(GEOFLOW_BINARY_DIR) / "test_data" / "system";
  const std::string name = preset + "_session2_" + std::to_string(static_cast<int>(seconds)) + "s_seed1_x0.5";
  const fs::path dir = root / name;
  if (sim_cache_detail::complete(dir)) return dir.string();
  fs::create_directories(root);
  const fs::path tmp = root / (name + ".tmp" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  SequenceOptions options;
  options.seconds = seconds;
  options.seed = 1;
  options.image_scale = 0.5;
  options.session2 = true;
  RenderSequenceOptions render;
  render.threads = 2;
  std::fprintf(stderr, "rendering %s into the test cache (once)\n", name.c_str());
  render_sequence(make_sequence_preset(preset, options), tmp.string(), render);
  if (!sim_cache_detail::complete(dir)) {
    fs::remove_all(dir, ec);
    fs::rename(tmp, dir, ec);
  }
  fs::remove_all(tmp, ec);
  return dir.string();
}

}  // namespace geoflow::test
