#include "io/euroc_reader.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "common/error.h"
#include "io/euroc_csv.h"
#include "io/imu_checks.h"
#include "io/file_checks.h"
#include "io/stream_sync.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

std::string ms_text(int64_t ns) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3f ms", static_cast<double>(ns) * 1e-6);
  return buffer;
}

// Why camera `k`'s frame at t found no partner: the nearest frame of the first camera that is
// too far away.
std::string unmatched_reason(const std::vector<std::vector<int64_t>>& stamps, std::size_t k, int64_t t,
                             int64_t tolerance_ns) {
  for (std::size_t j = 0; j < stamps.size(); ++j) {
    if (j == k) continue;
    const std::vector<int64_t>& s = stamps[j];
    int64_t nearest = -1;
    auto it = std::lower_bound(s.begin(), s.end(), t);
    if (it != s.end()) nearest = *it - t;
    if (it != s.begin()) {
      const int64_t before = t - *(it - 1);
      if (nearest < 0 || before < nearest) nearest = before;
    }
    if (nearest < 0) return "cam" + std::to_string(j) + " has no frames";
    if (nearest > tolerance_ns) {
      return "nearest cam" + std::to_string(j) + " frame is " + ms_text(nearest) + " away (tolerance " +
             ms_text(tolerance_ns) + ")";
    }
  }
  return "its partners within the tolerance were already matched to other frames";
}

}  // namespace

EurocReader::EurocReader(const std::string& dataset_dir, const DatasetReaderOptions& options)
    : FileDatasetReader(dataset_dir, options) {
  const fs::path given(dataset_dir);
  if (!is_dir(given)) throw InputError(dataset_dir, "dataset folder not found");
  fs::path mav0;
  fs::path base;  // where camchain.yaml and imu.yaml may be
  if (is_dir(given / "mav0")) {
    mav0 = given / "mav0";
    base = given;
  } else if (is_dir(given / "cam0")) {
    mav0 = given;
    base = given.parent_path().empty() ? given : given.parent_path();
  } else {
    throw InputError(dataset_dir, "not an EuRoC ASL folder: expected DIR/mav0/cam0/data.csv");
  }
  mav0_ = mav0.string();

  std::size_t num_cameras = 0;
  while (is_dir(mav0 / ("cam" + std::to_string(num_cameras)))) ++num_cameras;
  if (num_cameras == 0) {
    throw InputError((mav0 / "cam0").string(), "camera folder not found (expected mav0/cam0/data.csv)");
  }

  // IMU.
  const fs::path imu_dir = mav0 / "imu0";
  SE3 T_B_imu;
  if (optional_input_file(imu_dir / "data.csv")) {
    imu_ = read_euroc_imu_csv((imu_dir / "data.csv").string());
  } else {
    spdlog::warn("{}: no imu0/data.csv: reading without IMU", dataset_dir);
  }
  if (optional_input_file(imu_dir / "sensor.yaml")) {
    const ImuSensor sensor = read_imu_sensor_yaml((imu_dir / "sensor.yaml").string());
    imu_noise_ = sensor.noise;
    T_B_imu = sensor.T_B_S;
  }
  if (optional_input_file(base / "imu.yaml")) imu_noise_ = read_imu_yaml((base / "imu.yaml").string());

  // Calibration.
  const fs::path camchain = base / "camchain.yaml";
  if (optional_input_file(camchain)) {
    calibration_ = read_kalibr_rig_calibration(camchain.string());
    if (calibration_.rig.size() != num_cameras) {
      throw InputError(camchain.string(),
                       "has " + std::to_string(calibration_.rig.size()) + " cameras but " + mav0_ +
                           " has " + std::to_string(num_cameras) + " camera folders (cam0..cam" +
                           std::to_string(num_cameras == 0 ? 0 : num_cameras - 1) + ")");
    }
    camera_rates_hz_.assign(num_cameras, 0.0);
  } else {
    std::vector<RigCamera> cameras;
    for (std::size_t k = 0; k < num_cameras; ++k) {
      const std::string name = "cam" + std::to_string(k);
      EurocCameraSensor sensor =
          read_euroc_camera_sensor((mav0 / name / "sensor.yaml").string(), name);
      sensor.camera.T_b_c = T_B_imu.inverse() * sensor.camera.T_b_c;
      cameras.push_back(sensor.camera);
      camera_rates_hz_.push_back(sensor.rate_hz);
    }
    calibration_.rig = Rig(cameras);
    calibration_.timeshift_cam_imu_ns.assign(num_cameras, 0);
    calibration_.rostopics.assign(num_cameras, "");
  }

  // Camera streams and their synchronization.
  std::vector<std::vector<EurocImageEntry>> entries(num_cameras);
  std::vector<std::vector<int64_t>> stamps(num_cameras);
  for (std::size_t k = 0; k < num_cameras; ++k) {
    const fs::path csv = mav0 / ("cam" + std::to_string(k)) / "data.csv";
    entries[k] = read_euroc_image_csv(csv.string());
    if (entries[k].empty()) throw InputError(csv.string(), "no image rows");
    for (const EurocImageEntry& e : entries[k]) stamps[k].push_back(e.t_ns);
  }
  const auto image_path = [&](std::size_t k, const std::string& filename) {
    return (mav0 / ("cam" + std::to_string(k)) / "data" / filename).string();
  };
  const StreamSyncResult sync = synchronize_streams(stamps, options.sync_tolerance_ns);
  for (const auto& [k, i] : sync.unmatched) {
    report_.dropped.push_back({k, stamps[k][i], image_path(k, entries[k][i].filename),
                               unmatched_reason(stamps, k, stamps[k][i], options.sync_tolerance_ns)});
  }
  for (const std::vector<std::size_t>& group : sync.groups) {
    FrameFiles f;
    f.t_ns = stamps[0][group[0]];
    for (std::size_t k = 0; k < num_cameras; ++k) {
      f.camera_t_ns.push_back(stamps[k][group[k]]);
      f.images.push_back(image_path(k, entries[k][group[k]].filename));
    }
    frames_.push_back(std::move(f));
  }

  // Optional depth per camera, matched to that camera's frames.
  for (std::size_t k = 0; k < num_cameras; ++k) {
    const fs::path depth_dir = mav0 / ("depth" + std::to_string(k));
    if (!optional_input_file(depth_dir / "data.csv")) continue;
    if (!has_depth_) {
      has_depth_ = true;
      for (FrameFiles& f : frames_) {
        f.depth.assign(num_cameras, "");
        f.depth_t_ns = f.camera_t_ns;
      }
    }
    const std::vector<EurocImageEntry> depth_entries = read_euroc_image_csv((depth_dir / "data.csv").string());
    std::vector<int64_t> depth_stamps;
    for (const EurocImageEntry& e : depth_entries) depth_stamps.push_back(e.t_ns);
    std::vector<int64_t> frame_stamps;
    for (const FrameFiles& f : frames_) frame_stamps.push_back(f.camera_t_ns[k]);
    const std::vector<long> match = associate_nearest(frame_stamps, depth_stamps, options.depth_tolerance_ns);
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      if (match[i] >= 0) {
        frames_[i].depth[k] = (depth_dir / "data" / depth_entries[static_cast<std::size_t>(match[i])].filename).string();
        frames_[i].depth_t_ns[k] = depth_entries[static_cast<std::size_t>(match[i])].t_ns;
      } else {
        report_.missing_depth.push_back({k, frame_stamps[i], frames_[i].images[k],
                                         "no depth" + std::to_string(k) + " image within " +
                                             ms_text(options.depth_tolerance_ns)});
      }
    }
  }

  // How the IMU covers the images: warn about gaps, a late start, an empty file; refuse an IMU
  // on another clock (no overlap at all).
  if (is_file(imu_dir / "data.csv") && !frames_.empty()) {
    for (const std::string& w : imu_coverage_warnings(imu_, frames_.front().t_ns, frames_.back().t_ns,
                                                      (imu_dir / "data.csv").string())) {
      spdlog::warn("{}", w);
    }
  }

  // Optional ground truth.
  const fs::path gt = mav0 / "state_groundtruth_estimate0" / "data.csv";
  if (optional_input_file(gt)) {
    ground_truth_states_ = read_euroc_groundtruth(gt.string());
    for (const GroundTruthState& s : ground_truth_states_) ground_truth_.push_back({s.t_ns, s.T_w_b});
  }

  finalize();
}

}  // namespace geoflow
