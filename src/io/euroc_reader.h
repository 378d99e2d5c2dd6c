// Reader for EuRoC ASL folders with any number of cameras (mav0/cam0..camN-1), IMU, optional
// ground truth and per-camera depth; calibration from DIR/camchain.yaml or each sensor.yaml.
#pragma once

#include <string>
#include <vector>

#include "io/file_dataset_reader.h"
#include "io/trajectory.h"

namespace geoflow {

// Layout (see api.md): DIR/mav0/camK/{data.csv,data/*.png,sensor.yaml}, DIR/mav0/imu0/{data.csv,
// sensor.yaml}, optional DIR/mav0/state_groundtruth_estimate0/data.csv, optional
// DIR/mav0/depthK/{data.csv,data/*.png} (16-bit, options.depth_scale per metre), optional
// DIR/camchain.yaml (Kalibr; overrides the sensor.yaml files) and DIR/imu.yaml (Kalibr noise;
// overrides imu0/sensor.yaml). DIR may also be the mav0 folder itself.
//
// Cameras are discovered as cam0, cam1, ... up to the first missing folder. Without camchain.yaml
// the body frame is the IMU's: T_b_c = T_BS_imu^-1 * T_BS_cam (EuRoC's T_BS are w.r.t. a body
// frame B that is the IMU frame in the published data). Camera frames are grouped by timestamp
// within options.sync_tolerance_ns; frames without a partner in every camera are dropped and
// reported (sync_report() and spdlog warnings), never paired with a wrong frame.
class EurocReader : public FileDatasetReader {
 public:
  explicit EurocReader(const std::string& dataset_dir, const DatasetReaderOptions& options = {});

  std::string format() const override { return "euroc"; }
  const std::string& mav0_dir() const { return mav0_; }
  // EuRoC's full ground-truth states (with velocity and biases); empty when absent.
  const std::vector<GroundTruthState>& ground_truth_states() const { return ground_truth_states_; }
  // rate_hz of each camera's sensor.yaml (0 where unknown, e.g. with camchain.yaml only).
  const std::vector<double>& camera_rates_hz() const { return camera_rates_hz_; }

 private:
  std::string mav0_;
  std::vector<GroundTruthState> ground_truth_states_;
  std::vector<double> camera_rates_hz_;
};

}  // namespace geoflow
