#include "sim/dataset_writer.h"

#include <tbb/parallel_for.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "io/calibration.h"
#include "sim/render.h"

namespace geoflow {
namespace fs = std::filesystem;

namespace {

// Fast PNG encoding: simulated images compress well enough at level 1.
const std::vector<int> kPngParams = {cv::IMWRITE_PNG_COMPRESSION, 1};

void make_dirs(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw Error("cannot create folder " + p.string() + ": " + ec.message());
}

void write_png(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image, kPngParams);
  } catch (const cv::Exception& e) {
    throw Error("cannot write image " + path + ": " + e.what());
  }
  if (!ok) throw Error("cannot write image " + path);
}

std::ofstream open_text(const fs::path& p) {
  std::ofstream out(p);
  if (!out) throw Error("cannot write " + p.string());
  return out;
}

void close_text(std::ofstream& out, const fs::path& p) {
  out.close();
  if (!out) throw Error("error while writing " + p.string());
}

// Shortest decimal form that reads back to the same double.
std::string exact(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x);
  return std::string(buf, r.ptr);
}

void link_or_copy(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::remove(to, ec);
  fs::create_hard_link(from, to, ec);
  if (!ec) return;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw Error("cannot copy " + from.string() + " to " + to.string() + ": " + ec.message());
}

void check_increasing(const std::vector<int64_t>& stamps, int64_t t_ns) {
  if (!stamps.empty() && t_ns <= stamps.back()) {
    throw Error("dataset writer: frame timestamps must increase (" + std::to_string(t_ns) + " after " +
                std::to_string(stamps.back()) + ")");
  }
}

}  // namespace

std::string format_ns_as_seconds(int64_t t_ns) {
  const bool negative = t_ns < 0;
  const uint64_t magnitude = negative ? 0 - static_cast<uint64_t>(t_ns) : static_cast<uint64_t>(t_ns);
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%s%llu.%09llu", negative ? "-" : "",
                static_cast<unsigned long long>(magnitude / 1000000000ULL),
                static_cast<unsigned long long>(magnitude % 1000000000ULL));
  return buf;
}

EurocDatasetWriter::EurocDatasetWriter(const std::string& dir, const Rig& rig, double camera_rate_hz,
                                       const std::vector<int>& depth_cameras)
    : dir_(dir), rig_(rig), rate_hz_(camera_rate_hz), depth_cameras_(depth_cameras) {
  if (rig_.size() == 0) throw Error("EurocDatasetWriter: the rig has no camera");
  if (!(camera_rate_hz > 0.0)) throw Error("EurocDatasetWriter: the camera rate must be positive");
  for (int k : depth_cameras_) {
    if (k < 0 || static_cast<std::size_t>(k) >= rig_.size()) {
      throw Error("EurocDatasetWriter: depth camera " + std::to_string(k) + " is not in the rig");
    }
  }
  const fs::path mav0 = fs::path(dir_) / "mav0";
  for (std::size_t k = 0; k < rig_.size(); ++k) make_dirs(mav0 / ("cam" + std::to_string(k)) / "data");
  for (int k : depth_cameras_) make_dirs(mav0 / ("depth" + std::to_string(k)) / "data");
  make_dirs(mav0 / "imu0");
  make_dirs(mav0 / "state_groundtruth_estimate0");
}

std::string EurocDatasetWriter::image_path(std::size_t camera, int64_t t_ns) const {
  return (fs::path(dir_) / "mav0" / ("cam" + std::to_string(camera)) / "data" / (std::to_string(t_ns) + ".png"))
      .string();
}

std::string EurocDatasetWriter::depth_path(int camera, int64_t t_ns) const {
  return (fs::path(dir_) / "mav0" / ("depth" + std::to_string(camera)) / "data" / (std::to_string(t_ns) + ".png"))
      .string();
}

void EurocDatasetWriter::add_frame(int64_t t_ns, const std::vector<cv::Mat>& images,
                                   const std::vector<cv::Mat>& depth_m) {
  check_increasing(stamps_, t_ns);
  if (images.size() != rig_.size()) {
    throw Error("EurocDatasetWriter: " + std::to_string(images.size()) + " images for a rig of " +
                std::to_string(rig_.size()) + " cameras");
  }
  for (std::size_t k = 0; k < images.size(); ++k) {
    const CameraModel& m = rig_.model(k);
    if (images[k].type() != CV_8UC1 || images[k].cols != m.width() || images[k].rows != m.height()) {
      throw Error("EurocDatasetWriter: image of cam" + std::to_string(k) + " must be 8-bit gray " +
                  std::to_string(m.width()) + "x" + std::to_string(m.height()));
    }
  }
  for (int k : depth_cameras_) {
    if (static_cast<std::size_t>(k) >= depth_m.size() || depth_m[static_cast<std::size_t>(k)].type() != CV_32F) {
      throw Error("EurocDatasetWriter: missing CV_32F depth image for depth" + std::to_string(k));
    }
  }
  const std::size_t jobs = images.size() + depth_cameras_.size();
  tbb::parallel_for(std::size_t{0}, jobs, [&](std::size_t j) {
    if (j < images.size()) {
      write_png(image_path(j, t_ns), images[j]);
    } else {
      const int k = depth_cameras_[j - images.size()];
      write_png(depth_path(k, t_ns), depth_to_uint16(depth_m[static_cast<std::size_t>(k)], 5000.0));
    }
  });
  stamps_.push_back(t_ns);
}

void EurocDatasetWriter::finish(const ImuSamples& imu, const ImuNoise& noise,
                                const std::vector<GroundTruthState>& ground_truth) {
  const fs::path mav0 = fs::path(dir_) / "mav0";
  auto write_index = [&](const fs::path& folder) {
    const fs::path p = folder / "data.csv";
    std::ofstream out = open_text(p);
    out << "#timestamp [ns],filename\n";
    for (int64_t t : stamps_) out << t << ',' << t << ".png\n";
    close_text(out, p);
  };
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    const fs::path cam = mav0 / ("cam" + std::to_string(k));
    write_index(cam);
    write_euroc_camera_yaml((cam / "sensor.yaml").string(), rig_.camera(k), rate_hz_);
  }
  for (int k : depth_cameras_) write_index(mav0 / ("depth" + std::to_string(k)));

  const fs::path imu_csv = mav0 / "imu0" / "data.csv";
  std::ofstream out = open_text(imu_csv);
  out << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
         "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (const ImuSample& s : imu) {
    out << s.t_ns << ',' << exact(s.gyro.x()) << ',' << exact(s.gyro.y()) << ',' << exact(s.gyro.z()) << ','
        << exact(s.accel.x()) << ',' << exact(s.accel.y()) << ',' << exact(s.accel.z()) << '\n';
  }
  close_text(out, imu_csv);
  write_euroc_imu_yaml((mav0 / "imu0" / "sensor.yaml").string(), noise);

  write_euroc_groundtruth((mav0 / "state_groundtruth_estimate0" / "data.csv").string(), ground_truth);
  write_kalibr_camchain((fs::path(dir_) / "camchain.yaml").string(), rig_);
  write_tum_trajectory((fs::path(dir_) / "groundtruth_body.tum").string(), to_trajectory(ground_truth));
}

TumRgbdDatasetWriter::TumRgbdDatasetWriter(const std::string& dir, const Rig& rig) : dir_(dir), rig_(rig) {
  if (rig_.size() == 0) throw Error("TumRgbdDatasetWriter: the rig has no camera");
  make_dirs(fs::path(dir_) / "rgb");
  make_dirs(fs::path(dir_) / "depth");
}

void TumRgbdDatasetWriter::add_frame(int64_t t_ns, const cv::Mat& image, const cv::Mat& depth_m) {
  check_increasing(stamps_, t_ns);
  if (image.type() != CV_8UC1) throw Error("TumRgbdDatasetWriter: the image must be 8-bit gray");
  if (depth_m.type() != CV_32F || depth_m.size() != image.size()) {
    throw Error("TumRgbdDatasetWriter: the depth must be CV_32F metres of the image's size");
  }
  const std::string name = std::to_string(t_ns) + ".png";
  write_png((fs::path(dir_) / "rgb" / name).string(), image);
  write_png((fs::path(dir_) / "depth" / name).string(), depth_to_uint16(depth_m, 5000.0));
  stamps_.push_back(t_ns);
}

void TumRgbdDatasetWriter::add_frame_files(int64_t t_ns, const std::string& image_png, const std::string& depth_png) {
  check_increasing(stamps_, t_ns);
  const std::string name = std::to_string(t_ns) + ".png";
  link_or_copy(image_png, fs::path(dir_) / "rgb" / name);
  link_or_copy(depth_png, fs::path(dir_) / "depth" / name);
  stamps_.push_back(t_ns);
}

void TumRgbdDatasetWriter::finish(const ImuSamples& accelerometer, const Trajectory& ground_truth, bool camchain) {
  const fs::path root(dir_);
  auto write_list = [&](const std::string& file, const std::string& folder, const std::string& what) {
    const fs::path p = root / file;
    std::ofstream out = open_text(p);
    out << "# " << what << " (geoflow simulator)\n# timestamp filename\n";
    for (int64_t t : stamps_) out << format_ns_as_seconds(t) << ' ' << folder << '/' << t << ".png\n";
    close_text(out, p);
  };
  write_list("rgb.txt", "rgb", "gray images");
  write_list("depth.txt", "depth", "depth maps, 16-bit, 5000 per metre");
  const fs::path acc = root / "accelerometer.txt";
  std::ofstream out = open_text(acc);
  out << "# accelerometer data (body frame specific force, m/s^2)\n# timestamp ax ay az\n";
  for (const ImuSample& s : accelerometer) {
    out << format_ns_as_seconds(s.t_ns) << ' ' << exact(s.accel.x()) << ' ' << exact(s.accel.y()) << ' '
        << exact(s.accel.z()) << '\n';
  }
  close_text(out, acc);
  write_tum_trajectory((root / "groundtruth.txt").string(), ground_truth);
  if (camchain) write_kalibr_camchain((root / "camchain.yaml").string(), rig_);
}

}  // namespace geoflow
