// The tiny simulated recording the command tests share (room-stereo, 3 s, 0.4 resolution),
// rendered once with `geoflow simulate` into the build's test_data/app.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "cli_runner.h"

namespace cli_test {

inline std::string tiny_room_stereo_dataset() {
  namespace fs = std::filesystem;
  const fs::path cache = fs::path(GEOFLOW_BIN).parent_path().parent_path() / "test_data" / "app";
  const fs::path d = cache / "room-stereo_3s_x0.4";
  if (fs::exists(d / "simulation.txt")) return d.string();
  fs::create_directories(cache);
  const fs::path tmp = cache / ("tmp" + std::to_string(::getpid()));
  const CliResult r = run_geoflow("simulate --preset room-stereo --seconds 3 --image-scale 0.4 --threads 2 --out '" +
                                  tmp.string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::error_code ec;
  fs::rename(tmp, d, ec);  // fails harmlessly when another process got there first
  fs::remove_all(tmp, ec);
  return d.string();
}

// `geoflow run --save-map` on a dataset (trajectory and map written where asked) and a small
// vocabulary (k 8, L 3) trained on its images: what the map-loading command tests start from.
inline void save_map_and_train_vocabulary(const std::string& dataset, const std::string& trajectory,
                                          const std::string& map, const std::string& vocabulary) {
  const CliResult run = run_geoflow("run --dataset " + shell_quoted(dataset) + " --deterministic --quiet --out " +
                                    shell_quoted(trajectory) + " --save-map " + shell_quoted(map));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("map: " + map), std::string::npos) << run.output;
  const CliResult vocab = run_geoflow("vocab train --images " + shell_quoted(dataset) + " --out " +
                                      shell_quoted(vocabulary) +
                                      " --k 8 --levels 3 --max-images 12 --max-features 300 --threads 2");
  ASSERT_EQ(vocab.exit_code, 0) << vocab.output;
}

}  // namespace cli_test
