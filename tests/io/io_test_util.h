// Helpers for the io tests: a self-deleting temporary folder, text files, and fake EuRoC ASL
// datasets (PNG images whose pixels encode camera and frame, IMU CSV, sensor.yaml files).
#pragma once

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "camera/camera_factory.h"
#include "camera/rig.h"
#include "common/error.h"
#include "geometry/so3.h"
#include "imu/imu_types.h"
#include "io/calibration.h"
#include "io/euroc_csv.h"

namespace geoflow::test {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "geoflow_io_XXXXXX").string();
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    if (mkdtemp(buffer.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = buffer.data();
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

inline void write_file(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Replaces line `line_number` (1-based) of a text file; every line ends in '\n' afterwards.
inline void replace_line(const fs::path& file, int line_number, const std::string& text) {
  const std::string all = read_file(file);
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < all.size()) {
    const std::size_t end = all.find('\n', start);
    lines.push_back(all.substr(start, end - start));
    start = end == std::string::npos ? all.size() : end + 1;
  }
  lines.at(static_cast<std::size_t>(line_number - 1)) = text;
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  write_file(file, out);
}

// Runs f and returns the InputError it throws (the test fails when it throws nothing or another
// type).
template <class F>
InputError expect_input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return InputError("", "wrong exception type");
  }
  ADD_FAILURE() << "expected InputError, nothing was thrown";
  return InputError("", "nothing thrown");
}

// A camera whose intrinsics depend on k, alternating radtan / equidistant when `mix` is set.
inline RigCamera make_test_camera(int k, int width, int height, bool mix) {
  RigCamera camera;
  camera.name = "cam" + std::to_string(k);
  const double f = 0.8 * width + 3.25 * k;
  const std::vector<double> intrinsics = {f, f * 1.0011, width / 2.0 - 0.37 * k, height / 2.0 + 0.21 * k};
  if (mix && k % 2 == 1) {
    camera.model = make_camera_model("kannala-brandt", width, height, intrinsics,
                                     {0.0123 * k, -0.0031, 0.00047 * k, -0.00011});
  } else {
    camera.model = make_camera_model("pinhole-radtan", width, height, intrinsics,
                                     {-0.28 + 0.01 * k, 0.074, 0.00019 * (k + 1), 1.76e-05});
  }
  // Cameras on a ring around the body, each looking outwards, plus an irrational offset.
  const double yaw = 2.0 * M_PI * k / 5.0 + 0.1;
  camera.T_b_c = SE3(so3_exp(Eigen::Vector3d(0.3 + 0.01 * k, yaw, -0.2)),
                     Eigen::Vector3d(0.1 * std::cos(yaw), 0.1 * std::sin(yaw), 0.01 * k + 1.0 / 3.0));
  return camera;
}

inline Rig make_test_rig(int num_cameras, int width, int height, bool mix) {
  Rig rig;
  for (int k = 0; k < num_cameras; ++k) rig.add_camera(make_test_camera(k, width, height, mix));
  return rig;
}

// Gray value that encodes camera and frame, so a test can tell which file was loaded.
inline int pixel_code(int camera, int frame) { return (frame * 7 + camera * 40) % 251; }

struct FakeEuroc {
  fs::path dir;                              // dataset root (contains mav0)
  Rig rig;
  std::vector<std::vector<int64_t>> camera_t;  // per camera
  ImuSamples imu;
  ImuNoise noise;
};

struct FakeEurocSpec {
  int num_cameras = 2;
  int width = 32;
  int height = 24;
  int num_frames = 8;
  int64_t t0_ns = 1'403'715'273'262'142'976;
  int64_t frame_period_ns = 50'000'000;  // 20 Hz
  int64_t imu_period_ns = 5'000'000;     // 200 Hz
  int64_t imu_lead_ns = 20'000'000;      // IMU starts this long before the first frame
  int64_t imu_tail_ns = 30'000'000;      // ... and ends this long after the last
  bool mix_models = false;
  // Per-camera timestamp offset (jitter within the tolerance), index k; missing = 0.
  std::vector<int64_t> camera_offset_ns;
};

inline FakeEuroc make_fake_euroc(const fs::path& dir, const FakeEurocSpec& spec) {
  FakeEuroc fake;
  fake.dir = dir;
  fake.rig = make_test_rig(spec.num_cameras, spec.width, spec.height, spec.mix_models);
  const fs::path mav0 = dir / "mav0";
  for (int k = 0; k < spec.num_cameras; ++k) {
    const fs::path cam = mav0 / ("cam" + std::to_string(k));
    fs::create_directories(cam / "data");
    write_euroc_camera_yaml((cam / "sensor.yaml").string(), fake.rig.camera(static_cast<std::size_t>(k)), 20.0);
    std::vector<EurocImageEntry> entries;
    std::vector<int64_t> stamps;
    const int64_t offset = k < static_cast<int>(spec.camera_offset_ns.size()) ? spec.camera_offset_ns[static_cast<std::size_t>(k)] : 0;
    for (int i = 0; i < spec.num_frames; ++i) {
      const int64_t t = spec.t0_ns + i * spec.frame_period_ns + offset;
      const std::string name = std::to_string(t) + ".png";
      cv::Mat image(spec.height, spec.width, CV_8UC1, cv::Scalar(pixel_code(k, i)));
      cv::imwrite((cam / "data" / name).string(), image);
      entries.push_back({t, name, 0});
      stamps.push_back(t);
    }
    write_euroc_image_csv((cam / "data.csv").string(), entries);
    fake.camera_t.push_back(stamps);
  }
  const fs::path imu_dir = mav0 / "imu0";
  fs::create_directories(imu_dir);
  const int64_t t_end = spec.t0_ns + (spec.num_frames - 1) * spec.frame_period_ns + spec.imu_tail_ns;
  int n = 0;
  for (int64_t t = spec.t0_ns - spec.imu_lead_ns; t <= t_end; t += spec.imu_period_ns, ++n) {
    ImuSample s;
    s.t_ns = t;
    s.gyro = Eigen::Vector3d(0.001 * n, -0.002 * n, 0.1 + 1e-7 * n);
    s.accel = Eigen::Vector3d(0.05, -0.01 * n, 9.81 + 0.001 * n);
    fake.imu.push_back(s);
  }
  write_euroc_imu_csv((imu_dir / "data.csv").string(), fake.imu);
  fake.noise.gyroscope_noise_density = 1.1e-4;
  fake.noise.gyroscope_random_walk = 2.2e-5;
  fake.noise.accelerometer_noise_density = 3.3e-3;
  fake.noise.accelerometer_random_walk = 4.4e-4;
  fake.noise.rate_hz = 200.0;
  write_euroc_imu_yaml((imu_dir / "sensor.yaml").string(), fake.noise);
  return fake;
}

}  // namespace geoflow::test
