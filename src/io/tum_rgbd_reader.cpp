#include "io/tum_rgbd_reader.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "io/file_checks.h"
#include "io/stream_sync.h"
#include "io/imu_checks.h"
#include "io/text_table.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// "rgbd_dataset_freiburg2_desk" -> "fr2"; "" when the name says nothing.
std::string intrinsics_name_from_folder(const fs::path& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  const std::string name = lower(p.filename().string());
  for (const char* fr : {"1", "2", "3"}) {
    if (name.find(std::string("freiburg") + fr) != std::string::npos ||
        name.find(std::string("fr") + fr + "_") != std::string::npos ||
        name.find(std::string("fr") + fr) == 0) {
      return std::string("fr") + fr;
    }
  }
  return "";
}

}  // namespace

RigCamera tum_default_camera(const std::string& name, const std::string& source) {
  // Published on the TUM RGB-D dataset page ("Intrinsic Camera Calibration of the Kinect"):
  // fx fy cx cy and d0..d4 = k1 k2 p1 p2 k3 (OpenCV's order).
  std::vector<double> intrinsics;
  std::vector<double> distortion;
  const std::string n = lower(name);
  if (n == "fr1" || n == "freiburg1") {
    intrinsics = {517.3, 516.5, 318.6, 255.3};
    distortion = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  } else if (n == "fr2" || n == "freiburg2") {
    intrinsics = {520.9, 521.0, 325.1, 249.7};
    distortion = {0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
  } else if (n == "fr3" || n == "freiburg3") {
    intrinsics = {535.4, 539.2, 320.1, 247.6};  // images are already undistorted
  } else if (n == "ros" || n == "default") {
    intrinsics = {525.0, 525.0, 319.5, 239.5};
  } else {
    throw InputError(source, "unknown TUM intrinsics '" + name + "' (known: fr1, fr2, fr3, ros)");
  }
  RigCamera camera;
  camera.name = "cam0";
  camera.model = make_camera_model("pinhole-radtan", 640, 480, intrinsics, distortion);
  camera.T_b_c = SE3::identity();
  return camera;
}

std::vector<TumImageEntry> read_tum_image_list(const std::string& path) {
  std::vector<TumImageEntry> entries;
  int64_t previous_t = 0;
  int previous_line = 0;
  for (const TextLine& line : read_text_lines(path)) {
    const std::vector<std::string> fields = split_fields(line.text, ' ');
    if (fields.size() != 2) {
      throw InputError(path,
                       "expected 'timestamp filename' (2 fields), got " + std::to_string(fields.size()) +
                           ": " + line_excerpt(line.text),
                       line.number);
    }
    TumImageEntry e;
    e.t_ns = parse_seconds_to_ns(fields[0], path, line.number, "timestamp");
    e.path = fields[1];
    e.line = line.number;
    check_increasing_timestamp(e.t_ns, previous_t, previous_line, path, line.number);
    previous_t = e.t_ns;
    previous_line = line.number;
    entries.push_back(std::move(e));
  }
  return entries;
}

std::vector<AccelerometerSample> read_tum_accelerometer(const std::string& path) {
  std::vector<AccelerometerSample> samples;
  int64_t previous_t = 0;
  int previous_line = 0;
  for (const TextLine& line : read_text_lines(path)) {
    const std::vector<std::string> fields = split_fields(line.text, ' ');
    if (fields.size() != 4) {
      throw InputError(path, "expected 'timestamp ax ay az' (4 fields), got " + std::to_string(fields.size()) +
                                 ": " + line_excerpt(line.text),
                       line.number);
    }
    AccelerometerSample s;
    s.t_ns = parse_seconds_to_ns(fields[0], path, line.number, "timestamp");
    for (int i = 0; i < 3; ++i) {
      s.accel[i] = parse_double_field(fields[static_cast<std::size_t>(i + 1)], path, line.number,
                                      std::string("a") + "xyz"[i]);
    }
    check_accelerometer_sample(s.accel, path, line.number);
    check_increasing_timestamp(s.t_ns, previous_t, previous_line, path, line.number);
    previous_t = s.t_ns;
    previous_line = line.number;
    samples.push_back(s);
  }
  return samples;
}

TumRgbdReader::TumRgbdReader(const std::string& dataset_dir, const DatasetReaderOptions& options)
    : FileDatasetReader(dataset_dir, options) {
  const fs::path dir(dataset_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dataset_dir, "dataset folder not found");
  const fs::path rgb_list = dir / "rgb.txt";
  if (!is_file(rgb_list)) throw InputError(rgb_list.string(), "not a TUM RGB-D folder: rgb.txt not found");

  // Calibration.
  const fs::path camchain = dir / "camchain.yaml";
  if (optional_input_file(camchain)) {
    calibration_ = read_kalibr_rig_calibration(camchain.string());
    if (calibration_.rig.size() != 1) {
      throw InputError(camchain.string(), "a TUM RGB-D folder has one camera, the file has " +
                                              std::to_string(calibration_.rig.size()));
    }
    calibration_source_ = camchain.string();
  } else {
    std::string name = options.tum_intrinsics;
    if (name.empty()) name = intrinsics_name_from_folder(dir);
    if (name.empty()) {
      throw InputError(camchain.string(),
                       "not found, and the folder name does not say fr1/fr2/fr3: put a Kalibr "
                       "camchain.yaml beside rgb.txt or set dataset.tum_intrinsics (fr1, fr2, fr3, ros)");
    }
    calibration_.rig = Rig({tum_default_camera(name)});
    calibration_.timeshift_cam_imu_ns = {0};
    calibration_.rostopics = {""};
    calibration_source_ = "TUM " + name;
    spdlog::info("{}: using TUM's published {} intrinsics", dataset_dir, name);
  }

  const std::vector<TumImageEntry> rgb = read_tum_image_list(rgb_list.string());
  if (rgb.empty()) throw InputError(rgb_list.string(), "no image rows");
  std::vector<int64_t> rgb_t;
  for (const TumImageEntry& e : rgb) rgb_t.push_back(e.t_ns);

  const fs::path depth_list = dir / "depth.txt";
  std::vector<TumImageEntry> depth;
  std::vector<long> match(rgb.size(), -1);
  if (optional_input_file(depth_list)) {
    has_depth_ = true;
    depth = read_tum_image_list(depth_list.string());
    std::vector<int64_t> depth_t;
    for (const TumImageEntry& e : depth) depth_t.push_back(e.t_ns);
    match = associate_nearest(rgb_t, depth_t, options.depth_tolerance_ns);
  }
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const std::string image = (dir / rgb[i].path).string();
    if (has_depth_ && match[i] < 0) {
      char reason[96];
      std::snprintf(reason, sizeof(reason), "no depth image within %.3f ms",
                    static_cast<double>(options.depth_tolerance_ns) * 1e-6);
      report_.dropped.push_back({0, rgb[i].t_ns, image, reason});
      continue;
    }
    FrameFiles f;
    f.t_ns = rgb[i].t_ns;
    f.camera_t_ns = {rgb[i].t_ns};
    f.images = {image};
    if (has_depth_) {
      f.depth = {(dir / depth[static_cast<std::size_t>(match[i])].path).string()};
      f.depth_t_ns = {depth[static_cast<std::size_t>(match[i])].t_ns};
    }
    frames_.push_back(std::move(f));
  }

  if (optional_input_file(dir / "groundtruth.txt")) ground_truth_ = read_tum_trajectory((dir / "groundtruth.txt").string());
  if (optional_input_file(dir / "accelerometer.txt")) accelerometer_ = read_tum_accelerometer((dir / "accelerometer.txt").string());

  finalize();
}

}  // namespace geoflow
