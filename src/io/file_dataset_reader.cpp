#include "io/file_dataset_reader.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "common/error.h"

namespace geoflow {
namespace {

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// cv::imread returns an empty Mat both for a missing and a corrupt file; say which.
cv::Mat read_image_checked(const std::string& file, int flags) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw InputError(file, "image file not found");
  cv::Mat image;
  try {
    image = cv::imread(file, flags);
  } catch (const cv::Exception& e) {
    throw InputError(file, std::string("cannot decode image: ") + e.what());
  }
  if (image.empty()) {
    throw InputError(file, "cannot read image (corrupt or not a supported image format)");
  }
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    // e.g. a float TIFF under a .png name: OpenCV decodes by content, not by extension.
    static const char* kDepthNames[] = {"8-bit", "8-bit signed", "16-bit", "16-bit signed",
                                        "32-bit integer", "32-bit float", "64-bit float", "16-bit float"};
    const int depth = image.depth();
    throw InputError(file, std::string("is a ") + (depth >= 0 && depth < 8 ? kDepthNames[depth] : "non-integer") +
                               " image; expected 8- or 16-bit unsigned pixels");
  }
  return image;
}

}  // namespace

void log_sync_report(const std::string& dataset, const SyncReport& report) {
  constexpr std::size_t kMaxLines = 10;
  for (std::size_t i = 0; i < report.dropped.size() && i < kMaxLines; ++i) {
    const DroppedFrame& d = report.dropped[i];
    spdlog::warn("{}: dropped cam{} frame at {} ns ({}): {}", dataset, d.camera, d.t_ns, d.file, d.reason);
  }
  for (std::size_t i = 0; i < report.missing_depth.size() && i < kMaxLines; ++i) {
    const DroppedFrame& d = report.missing_depth[i];
    spdlog::warn("{}: cam{} frame at {} ns has no depth: {}", dataset, d.camera, d.t_ns, d.reason);
  }
  if (!report.dropped.empty() || !report.missing_depth.empty()) {
    spdlog::warn("{}: {}", dataset, report.summary());
  }
}

FileDatasetReader::FileDatasetReader(std::string path, DatasetReaderOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  if (options_.sync_tolerance_ns < 0) throw Error("dataset sync tolerance must be >= 0");
  if (options_.depth_tolerance_ns < 0) throw Error("dataset depth tolerance must be >= 0");
  if (!(options_.depth_scale > 0.0)) throw Error("dataset depth scale must be > 0");
}

void FileDatasetReader::finalize() {
  report_.synchronized_frames = frames_.size();
  // IMU partition over all synchronized frames: frame i owns (t_{i-1}, t_i].
  imu_end_.resize(frames_.size());
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const int64_t t = frames_[i].t_ns;
    imu_end_[i] = static_cast<std::size_t>(
        std::upper_bound(imu_.begin(), imu_.end(), t,
                         [](int64_t value, const ImuSample& s) { return value < s.t_ns; }) -
        imu_.begin());
  }
  first_ = 0;
  last_ = frames_.size();
  if (!frames_.empty()) {
    const int64_t t0 = frames_.front().t_ns;
    while (first_ < last_ && frames_[first_].t_ns < t0 + options_.start_offset_ns) ++first_;
    if (options_.end_offset_ns >= 0) {
      std::size_t end = first_;
      while (end < last_ && frames_[end].t_ns <= t0 + options_.end_offset_ns) ++end;
      last_ = end;
    }
  }
  cursor_ = first_;
  log_sync_report(path_, report_);
}

cv::Mat FileDatasetReader::load_image(const std::string& file, std::size_t camera) const {
  cv::Mat image = read_image_checked(file, cv::IMREAD_UNCHANGED);
  const CameraModel& model = rig().model(camera);
  if (image.cols != model.width() || image.rows != model.height()) {
    throw InputError(file, "image is " + size_text(image.cols, image.rows) + " but the calibration of " +
                               rig().camera(camera).name + " says " +
                               size_text(model.width(), model.height()));
  }
  if (options_.grayscale && image.channels() > 1) {
    cv::Mat gray;
    cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    image = gray;
  }
  if (options_.grayscale && image.depth() == CV_16U) {
    // 16-bit intensity: 10-, 12- or 14-bit sensors fill only the low bits; dividing by 256 would
    // leave them near black. The bits in use are the config's or settled at the first image.
    if (image_bits_.size() <= camera) {
      image_bits_.resize(camera + 1, 0);
      image_bits_exceeded_.resize(camera + 1, false);
    }
    double max_value = 0.0;
    cv::minMaxLoc(image, nullptr, &max_value);
    int& bits = image_bits_[camera];
    if (bits == 0) {
      bits = options_.image_bits;
      if (bits == 0) {
        bits = 10;
        while (bits < 16 && max_value >= static_cast<double>(1 << bits)) ++bits;
        spdlog::info("{}: 16-bit images with values up to {}: read as {}-bit (dataset.image_bits sets it)",
                     rig().camera(camera).name, static_cast<int>(max_value), bits);
      }
    }
    if (max_value >= static_cast<double>(1 << bits) && !image_bits_exceeded_[camera]) {
      image_bits_exceeded_[camera] = true;
      spdlog::warn("{}: {} has values up to {}, beyond {}-bit: they saturate (set dataset.image_bits)", rig().camera(camera).name,
                   file, static_cast<int>(max_value), bits);
    }
    cv::Mat gray8;
    image.convertTo(gray8, CV_8U, 1.0 / static_cast<double>(1 << (bits - 8)));
    image = gray8;
  }
  return image;
}

cv::Mat FileDatasetReader::load_depth(const std::string& file, std::size_t camera) const {
  const cv::Mat raw = read_image_checked(file, cv::IMREAD_UNCHANGED);
  if (raw.type() != CV_16UC1) {
    throw InputError(file, "depth image must be 16-bit single-channel (units of 1/" +
                               std::to_string(options_.depth_scale) + " m)");
  }
  const CameraModel& model = rig().model(camera);
  if (raw.cols != model.width() || raw.rows != model.height()) {
    throw InputError(file, "depth image is " + size_text(raw.cols, raw.rows) + " but the calibration of " +
                               rig().camera(camera).name + " says " +
                               size_text(model.width(), model.height()));
  }
  cv::Mat metres;
  raw.convertTo(metres, CV_32F, 1.0 / options_.depth_scale);
  return metres;
}

bool FileDatasetReader::next(MultiFrame* frame) {
  if (cursor_ >= last_) return false;
  const std::size_t i = cursor_;
  const FrameFiles& files = frames_[i];
  MultiFrame out;
  out.index = i - first_;
  out.t_ns = files.t_ns;
  out.camera_t_ns = files.camera_t_ns;
  for (std::size_t k = 0; k < files.images.size(); ++k) out.images.push_back(load_image(files.images[k], k));
  if (has_depth_) {
    for (std::size_t k = 0; k < files.images.size(); ++k) {
      const bool present = k < files.depth.size() && !files.depth[k].empty();
      out.depth.push_back(present ? load_depth(files.depth[k], k) : cv::Mat());
      out.depth_t_ns.push_back(k < files.depth_t_ns.size() ? files.depth_t_ns[k] : files.camera_t_ns.at(k));
    }
  }
  const std::size_t imu_begin = i == 0 ? 0 : imu_end_[i - 1];
  out.imu.assign(imu_.begin() + static_cast<std::ptrdiff_t>(imu_begin),
                 imu_.begin() + static_cast<std::ptrdiff_t>(imu_end_[i]));
  *frame = std::move(out);
  ++cursor_;
  return true;
}

}  // namespace geoflow
