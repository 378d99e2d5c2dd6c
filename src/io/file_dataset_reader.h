// The part every on-disk dataset reader shares: a precomputed list of synchronized frames (file
// paths), lazy image and depth loading with checks, the IMU partition and the time-range cut.
#pragma once

#include <string>
#include <vector>

#include "io/dataset_reader.h"

namespace geoflow {

// Files of one synchronized multi-frame.
struct FrameFiles {
  int64_t t_ns = 0;
  std::vector<int64_t> camera_t_ns;
  std::vector<std::string> images;  // one path per camera
  std::vector<std::string> depth;   // one path per camera ("" = none) when the dataset has depth
  std::vector<int64_t> depth_t_ns;  // their timestamps (empty: the camera's own)
};

class FileDatasetReader : public DatasetReader {
 public:
  const std::string& path() const override { return path_; }
  const RigCalibration& calibration() const override { return calibration_; }
  bool has_depth() const override { return has_depth_; }
  bool has_imu() const override { return !imu_.empty(); }
  std::optional<ImuNoise> imu_noise() const override { return imu_noise_; }
  const ImuSamples& imu_samples() const override { return imu_; }
  bool has_ground_truth() const override { return !ground_truth_.empty(); }
  const Trajectory& ground_truth() const override { return ground_truth_; }
  std::size_t num_frames() const override { return last_ - first_; }
  bool next(MultiFrame* frame) override;
  void rewind() override { cursor_ = first_; }
  const SyncReport& sync_report() const override { return report_; }

  const DatasetReaderOptions& options() const { return options_; }

 protected:
  FileDatasetReader(std::string path, DatasetReaderOptions options);

  // Subclass constructors fill these, then call finalize().
  RigCalibration calibration_;
  std::vector<FrameFiles> frames_;  // every synchronized frame, increasing t_ns
  bool has_depth_ = false;
  ImuSamples imu_;
  std::optional<ImuNoise> imu_noise_;
  Trajectory ground_truth_;
  SyncReport report_;

  // Applies the time range, computes the IMU partition and logs the sync report.
  void finalize();

 private:
  cv::Mat load_image(const std::string& file, std::size_t camera) const;
  cv::Mat load_depth(const std::string& file, std::size_t camera) const;

  std::string path_;
  DatasetReaderOptions options_;
  // Per camera: the bits in use of its 16-bit images, settled at its first one (0 = not yet),
  // and whether a later image exceeding them was reported.
  mutable std::vector<int> image_bits_;
  mutable std::vector<bool> image_bits_exceeded_;
  std::vector<std::size_t> imu_end_;  // imu_[imu_end_[i-1] .. imu_end_[i]) belong to frame i
  std::size_t first_ = 0;
  std::size_t last_ = 0;
  std::size_t cursor_ = 0;
};

// Logs each dropped frame (the first few individually, then a count) with spdlog::warn.
void log_sync_report(const std::string& dataset, const SyncReport& report);

}  // namespace geoflow
