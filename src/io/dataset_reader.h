// The dataset reader interface: synchronized multi-camera frames with depth and the IMU samples
// since the previous frame, the rig calibration, ground truth, and a report of dropped frames.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "imu/imu_types.h"
#include "io/calibration.h"
#include "io/dataset_options.h"
#include "io/trajectory.h"

namespace geoflow {

struct MultiFrame {
  std::size_t index = 0;              // 0-based among the frames this reader delivers
  int64_t t_ns = 0;                   // camera 0's timestamp (TUM: the RGB image's)
  std::vector<int64_t> camera_t_ns;   // each camera's own timestamp (within the tolerance)
  // One per camera. 8-bit gray when options.grayscale (the default), else as stored on disk.
  std::vector<cv::Mat> images;
  // Empty when the dataset has no depth; otherwise one per camera, CV_32FC1 in metres
  // (16-bit value / depth_scale), 0 = no measurement, and an empty Mat for a camera without a
  // depth image at this time (listed in the sync report).
  std::vector<cv::Mat> depth;
  // Each depth image's own timestamp, one per entry of `depth` (a Kinect's depth and colour
  // frames are associated within a tolerance, up to ~17 ms apart on TUM RGB-D).
  std::vector<int64_t> depth_t_ns;
  // IMU samples with t_prev < t <= t_ns, t_prev the previous synchronized frame of the dataset
  // (all earlier samples for the first one): consecutive frames partition the IMU timeline.
  ImuSamples imu;
};

struct DroppedFrame {
  std::size_t camera = 0;
  int64_t t_ns = 0;
  std::string file;    // the image (or depth image) that was not used
  std::string reason;
};

struct SyncReport {
  std::size_t synchronized_frames = 0;   // multi-frames formed (before the time-range cut)
  std::vector<DroppedFrame> dropped;     // camera frames without partners in every camera
  std::vector<DroppedFrame> missing_depth;  // frames delivered without a depth image
  std::string summary() const;
};

// A dataset on disk read one multi-frame at a time; images are loaded lazily in next().
class DatasetReader {
 public:
  virtual ~DatasetReader() = default;

  virtual std::string format() const = 0;  // "euroc", "tum" or "kitti"
  virtual const std::string& path() const = 0;

  virtual const RigCalibration& calibration() const = 0;
  const Rig& rig() const { return calibration().rig; }
  std::size_t num_cameras() const { return rig().size(); }

  virtual bool has_depth() const = 0;
  virtual bool has_imu() const = 0;
  // Noise model from the dataset's IMU yaml, when it has one.
  virtual std::optional<ImuNoise> imu_noise() const = 0;
  // All IMU samples of the dataset (empty without IMU).
  virtual const ImuSamples& imu_samples() const = 0;

  // Ground-truth body poses T_w_b (empty when the dataset has none).
  virtual bool has_ground_truth() const = 0;
  virtual const Trajectory& ground_truth() const = 0;

  // Synchronized frames inside the selected time range.
  virtual std::size_t num_frames() const = 0;
  // Fills *frame with the next multi-frame; false after the last. Throws InputError for an
  // unreadable image or one whose size differs from the calibration.
  virtual bool next(MultiFrame* frame) = 0;
  // Starts again at the first frame.
  virtual void rewind() = 0;

  virtual const SyncReport& sync_report() const = 0;
};

// format "euroc", "tum" or "kitti" (InputError otherwise).
std::unique_ptr<DatasetReader> open_dataset(const std::string& format, const std::string& path,
                                            const DatasetReaderOptions& options = {});

}  // namespace geoflow
