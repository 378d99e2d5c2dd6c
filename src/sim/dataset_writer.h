// Writers of simulated sequences in the folder layouts the dataset readers accept (api.md):
// EuRoC ASL (N cameras, optional per-camera depth, IMU, ground truth, Kalibr camchain) and TUM RGB-D.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "imu/imu_types.h"
#include "io/trajectory.h"

namespace geoflow {

// "1403715273.262142976": integer ns as seconds with exactly 9 decimals (no rounding).
std::string format_ns_as_seconds(int64_t t_ns);

// DIR/mav0/camK/{data.csv, data/<t_ns>.png, sensor.yaml}, DIR/mav0/depthK/{data.csv,
// data/<t_ns>.png} (16-bit, 5000 per metre) for the depth cameras, DIR/mav0/imu0/{data.csv,
// sensor.yaml}, DIR/mav0/state_groundtruth_estimate0/data.csv (pose, velocity and the true gyro
// and accelerometer biases), DIR/camchain.yaml (Kalibr) and DIR/groundtruth_body.tum (TUM body
// poses at the ground-truth rate). Images are written as frames arrive (in parallel over the
// cameras); the index and calibration files by finish(). Throws geoflow::Error on I/O failure.
class EurocDatasetWriter {
 public:
  EurocDatasetWriter(const std::string& dir, const Rig& rig, double camera_rate_hz,
                     const std::vector<int>& depth_cameras = {});

  // One synchronized frame: an 8-bit gray image per camera and, for each depth camera, a CV_32F
  // depth image in metres (indexed by camera; other entries may be empty). Timestamps must increase.
  void add_frame(int64_t t_ns, const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& depth_m = {});

  void finish(const ImuSamples& imu, const ImuNoise& noise, const std::vector<GroundTruthState>& ground_truth);

  const std::string& dir() const { return dir_; }
  std::string image_path(std::size_t camera, int64_t t_ns) const;
  std::string depth_path(int camera, int64_t t_ns) const;
  std::size_t frames() const { return stamps_.size(); }

 private:
  std::string dir_;
  Rig rig_;
  double rate_hz_;
  std::vector<int> depth_cameras_;
  std::vector<int64_t> stamps_;
};

// TUM RGB-D: DIR/rgb/<t_ns>.png, DIR/depth/<t_ns>.png (16-bit, 5000 per metre), rgb.txt and
// depth.txt (`t_seconds rgb/<t_ns>.png`), groundtruth.txt (body poses T_w_b, TUM format),
// accelerometer.txt (`t ax ay az`, body frame specific force) and camchain.yaml (Kalibr, relating
// the body to the camera). Images may be hard links to files already written (EuRoC layout in the
// same folder), so both layouts of one sequence share the pixels on disk.
class TumRgbdDatasetWriter {
 public:
  TumRgbdDatasetWriter(const std::string& dir, const Rig& rig);

  void add_frame(int64_t t_ns, const cv::Mat& image, const cv::Mat& depth_m);
  // Links (or copies, where links fail) existing PNG files instead of encoding again.
  void add_frame_files(int64_t t_ns, const std::string& image_png, const std::string& depth_png);

  // `camchain` false when another writer already wrote DIR/camchain.yaml for the same rig.
  void finish(const ImuSamples& accelerometer, const Trajectory& ground_truth, bool camchain = true);

 private:
  std::string dir_;
  Rig rig_;
  std::vector<int64_t> stamps_;
};

}  // namespace geoflow
