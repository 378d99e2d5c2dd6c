// A dataset reader that decodes the next frames on a thread of its own: image decoding (PNG,
// 15 % of a three-fisheye run's time) leaves the tracker's thread and runs on a free core.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "io/dataset_reader.h"

namespace geoflow {

class PrefetchingReader : public DatasetReader {
 public:
  // Reads ahead at most `capacity` (>= 1) frames of `inner`, from the first next() on. The
  // frames, their order and the errors are those of `inner`: an error is thrown by the next()
  // that would have thrown it, after the frames before it.
  PrefetchingReader(std::unique_ptr<DatasetReader> inner, std::size_t capacity);
  ~PrefetchingReader() override;
  PrefetchingReader(const PrefetchingReader&) = delete;
  PrefetchingReader& operator=(const PrefetchingReader&) = delete;

  std::string format() const override { return inner_->format(); }
  const std::string& path() const override { return inner_->path(); }
  const RigCalibration& calibration() const override { return inner_->calibration(); }
  bool has_depth() const override { return inner_->has_depth(); }
  bool has_imu() const override { return inner_->has_imu(); }
  std::optional<ImuNoise> imu_noise() const override { return inner_->imu_noise(); }
  const ImuSamples& imu_samples() const override { return inner_->imu_samples(); }
  bool has_ground_truth() const override { return inner_->has_ground_truth(); }
  const Trajectory& ground_truth() const override { return inner_->ground_truth(); }
  std::size_t num_frames() const override { return inner_->num_frames(); }
  const SyncReport& sync_report() const override { return inner_->sync_report(); }

  bool next(MultiFrame* frame) override;
  void rewind() override;

 private:
  void read_ahead();
  void stop_thread();

  std::unique_ptr<DatasetReader> inner_;  // used by the thread only while it runs
  std::size_t capacity_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<MultiFrame> ready_;
  bool finished_ = false;      // the inner reader returned false or threw
  std::exception_ptr error_;   // what it threw, after the frames in ready_
  bool stopping_ = false;
};

}  // namespace geoflow
