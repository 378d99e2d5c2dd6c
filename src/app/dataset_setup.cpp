#include "app/dataset_setup.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/input_file.h"
#include "io/calibration.h"
#include "system/rig_defaults.h"

namespace geoflow {

namespace fs = std::filesystem;

bool config_sets(const SystemConfig& config, const std::string& key) {
  for (const std::string& k : config.keys_from_file) {
    if (k == key) return true;
  }
  return false;
}

std::string detect_format(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "dataset folder not found");
  if (fs::is_directory(fs::path(dir) / "mav0", ec) || fs::is_directory(fs::path(dir) / "cam0", ec)) return "euroc";
  if (fs::is_regular_file(fs::path(dir) / "rgb.txt", ec)) return "tum";
  if (fs::is_regular_file(fs::path(dir) / "calib.txt", ec) && fs::is_regular_file(fs::path(dir) / "times.txt", ec) &&
      fs::is_directory(fs::path(dir) / "image_0", ec)) {
    return "kitti";
  }
  throw InputError(dir,
                   "not a dataset folder: expected mav0/ (EuRoC ASL), rgb.txt (TUM RGB-D) or calib.txt + times.txt + "
                   "image_0/ (KITTI odometry sequence); give --format");
}

Rig calibration_override(const std::string& path, const Rig& dataset_rig) {
  require_input_file(path, "Kalibr camchain file");
  const RigCalibration calib = read_kalibr_rig_calibration(path);
  if (calib.rig.size() != dataset_rig.size()) {
    throw InputError(path, "has " + std::to_string(calib.rig.size()) + " cameras but the dataset has " +
                               std::to_string(dataset_rig.size()));
  }
  for (std::size_t k = 0; k < calib.rig.size(); ++k) {
    const CameraModel& a = calib.rig.model(k);
    const CameraModel& b = dataset_rig.model(k);
    if (a.width() != b.width() || a.height() != b.height()) {
      throw InputError(path, "cam" + std::to_string(k) + " is " + std::to_string(a.width()) + "x" +
                                 std::to_string(a.height()) + " but the dataset's images are " +
                                 std::to_string(b.width()) + "x" + std::to_string(b.height()));
    }
  }
  return calib.rig;
}

ConfiguredDataset open_configured_dataset(const DatasetArguments& args,
                                          const std::function<void(SystemConfig*)>& adjust) {
  ConfiguredDataset out;
  SystemConfig& config = out.config;
  config = args.config.empty() ? default_system_config() : load_system_config(args.config);
  if (!args.format.empty()) {
    config.dataset.format = args.format;
  } else if (!config_sets(config, "dataset.format")) {
    config.dataset.format = detect_format(args.dataset);
  }
  if (adjust) adjust(&config);
  out.reader = open_dataset(config.dataset.format, args.dataset, config.reader_options());
  out.sensors = sensors_from_reader(*out.reader);
  if (!args.calib.empty()) out.sensors.rig = calibration_override(args.calib, out.sensors.rig);
  // The options that depend on the rig are checked against it now, before any frame runs.
  const std::size_t cameras = out.sensors.rig.size();
  if (config.dataset.camera_count > 0 && static_cast<std::size_t>(config.dataset.camera_count) > cameras) {
    throw InputError(config.source, "dataset.camera_count is " + std::to_string(config.dataset.camera_count) +
                                        " but the dataset " + args.dataset + " has " + std::to_string(cameras) +
                                        " camera(s)");
  }
  out.sensors.rig = first_cameras(out.sensors.rig, config.dataset.camera_count);
  if (config.output.trajectory_frame == "camera" &&
      static_cast<std::size_t>(config.output.trajectory_camera) >= out.sensors.rig.size()) {
    throw InputError(config.source, "output.trajectory_camera is " + std::to_string(config.output.trajectory_camera) +
                                        " but the rig has " + std::to_string(out.sensors.rig.size()) +
                                        " camera(s) (0.." + std::to_string(out.sensors.rig.size() - 1) + ")");
  }
  config = adapt_config_to_rig(config, out.sensors.rig, &out.notes);
  validate_system_config(config);
  return out;
}

std::size_t frames_to_run(const DatasetReader& reader, long long max_frames, const std::string& dataset) {
  const std::size_t available = reader.num_frames();
  const std::size_t total =
      max_frames > 0 ? std::min<std::size_t>(available, static_cast<std::size_t>(max_frames)) : available;
  if (total == 0) throw InputError(dataset, "the dataset has no synchronized frames in the selected range");
  return total;
}

void write_text_file(const std::string& path, const std::string& text) { write_file_atomically(path, text); }

}  // namespace geoflow
