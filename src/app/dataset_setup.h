// What geoflow run and geoflow localize share before their pipelines start: the configuration
// (file or defaults), the dataset's format and reader, --calib, the frame budget, output files.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "system/system.h"

namespace geoflow {

struct DatasetArguments {
  std::string dataset;
  std::string format;  // "" = the config's when it sets one, else detected from the folder
  std::string calib;   // Kalibr camchain replacing the dataset's calibration ("" = none)
  std::string config;  // YAML configuration ("" = defaults)
};

struct ConfiguredDataset {
  SystemConfig config;  // adapted to the rig (defaults derived from the calibration) and validated
  std::unique_ptr<DatasetReader> reader;
  SystemSensors sensors;           // the rig after --calib and dataset.camera_count
  std::vector<std::string> notes;  // the options derived from the calibration, for the log
};

// Loads the configuration, settles the dataset format, calls `adjust` on the configuration (the
// command's own flags; it may throw), opens the dataset, applies --calib and camera_count, adapts
// the configuration to the rig and validates it.
ConfiguredDataset open_configured_dataset(const DatasetArguments& args,
                                          const std::function<void(SystemConfig*)>& adjust);

// Whether the configuration file set `key` (e.g. "dataset.format").
bool config_sets(const SystemConfig& config, const std::string& key);
// euroc when DIR/mav0 or DIR/cam0 exists, tum when DIR/rgb.txt does, kitti when DIR/calib.txt,
// DIR/times.txt and DIR/image_0/ do; InputError otherwise.
std::string detect_format(const std::string& dir);
// The rig of a --calib file; it must have the dataset's cameras and image sizes (InputError).
Rig calibration_override(const std::string& path, const Rig& dataset_rig);
// The frames a run takes: all, or the first max_frames (> 0); InputError naming the dataset
// when there are none.
std::size_t frames_to_run(const DatasetReader& reader, long long max_frames, const std::string& dataset);
// Writes `text` to `path` (replacing it); Error naming the path when that fails.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace geoflow
