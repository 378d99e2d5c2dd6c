// Reader for TUM RGB-D folders: rgb.txt / depth.txt associated by nearest timestamp, 16-bit depth
// converted to float metres, groundtruth.txt, accelerometer.txt, calibration from camchain.yaml
// or TUM's published fr1/fr2/fr3 intrinsics.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "io/file_dataset_reader.h"

namespace geoflow {

struct AccelerometerSample {
  int64_t t_ns = 0;
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // m/s^2, the Kinect's own (uncalibrated) frame
};

// TUM's published intrinsics of the RGB camera (640x480): "fr1", "fr2", "fr3" (factory values
// of the Freiburg 3 Kinect, no distortion) or "ros" (ROS's default 525, 525, 319.5, 239.5).
// Unknown names throw InputError naming `source`.
RigCamera tum_default_camera(const std::string& name, const std::string& source = "tum_intrinsics");

// The body frame is the RGB camera's (T_b_c = identity; TUM's ground truth is the camera pose),
// unless camchain.yaml beside the files says otherwise. Depth is delivered as CV_32FC1 metres
// (uint16 / options.depth_scale, 0 = missing). With depth.txt present, an RGB frame without a depth
// image within options.depth_tolerance_ns is dropped (listed in the sync report), as TUM's
// associate.py does. The accelerometer has no gyroscope beside it, so has_imu() is false and the
// samples are available through accelerometer().
class TumRgbdReader : public FileDatasetReader {
 public:
  explicit TumRgbdReader(const std::string& dataset_dir, const DatasetReaderOptions& options = {});

  std::string format() const override { return "tum"; }
  const std::vector<AccelerometerSample>& accelerometer() const { return accelerometer_; }
  // Where the intrinsics came from: the camchain.yaml path or "TUM fr1" etc.
  const std::string& calibration_source() const { return calibration_source_; }

 private:
  std::vector<AccelerometerSample> accelerometer_;
  std::string calibration_source_;
};

// Reads a TUM `t_seconds path` list (rgb.txt, depth.txt); paths relative to the list's folder.
struct TumImageEntry {
  int64_t t_ns = 0;
  std::string path;  // as written in the file
  int line = 0;
};
std::vector<TumImageEntry> read_tum_image_list(const std::string& path);

// accelerometer.txt: `t ax ay az`.
std::vector<AccelerometerSample> read_tum_accelerometer(const std::string& path);

}  // namespace geoflow
