#include "io/imu_checks.h"

#include <cmath>
#include <cstdio>

#include "common/error.h"

namespace geoflow {
namespace {

std::string seconds_text(int64_t ns) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3f s", 1e-9 * static_cast<double>(ns));
  return buf;
}

void check_axes(const Eigen::Vector3d& v, double limit, const char* what, const char* unit, const std::string& file,
                int line) {
  for (int i = 0; i < 3; ++i) {
    if (!(std::abs(v[i]) <= limit)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s %c = %g %s is beyond any real IMU (|value| <= %g); wrong units or corrupt data",
                    what, "xyz"[i], v[i], unit, limit);
      throw InputError(file, buf, line);
    }
  }
}

}  // namespace

void check_imu_sample(const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel, const std::string& file, int line) {
  check_axes(gyro, kMaxPlausibleGyroRadS, "gyro", "rad/s", file, line);
  check_axes(accel, kMaxPlausibleAccelMS2, "accelerometer", "m/s^2", file, line);
}

void check_accelerometer_sample(const Eigen::Vector3d& accel, const std::string& file, int line) {
  check_axes(accel, kMaxPlausibleAccelMS2, "accelerometer", "m/s^2", file, line);
}

std::vector<std::string> imu_coverage_warnings(const ImuSamples& imu, int64_t first_image_ns, int64_t last_image_ns,
                                               const std::string& file) {
  std::vector<std::string> warnings;
  if (imu.empty()) {
    warnings.push_back(file + ": no IMU samples: the run is visual-only");
    return warnings;
  }
  const int64_t max_gap_ns = static_cast<int64_t>(kMaxImuGapS * 1e9);
  if (imu.back().t_ns < first_image_ns || imu.front().t_ns > last_image_ns) {
    throw InputError(file, "the IMU samples (" + std::to_string(imu.front().t_ns) + " .. " +
                               std::to_string(imu.back().t_ns) + " ns) do not overlap the images (" +
                               std::to_string(first_image_ns) + " .. " + std::to_string(last_image_ns) +
                               " ns): another clock or unit; fix the timestamps or run with --no-imu");
  }
  if (imu.front().t_ns > first_image_ns + max_gap_ns) {
    warnings.push_back(file + ": the IMU starts " + seconds_text(imu.front().t_ns - first_image_ns) +
                       " after the first image: the frames before have no inertial prediction");
  }
  if (imu.back().t_ns < last_image_ns - max_gap_ns) {
    warnings.push_back(file + ": the IMU ends " + seconds_text(last_image_ns - imu.back().t_ns) +
                       " before the last image: the frames after have no inertial prediction");
  }
  std::size_t gaps = 0;
  int64_t largest = 0, largest_at = 0;
  for (std::size_t i = 1; i < imu.size(); ++i) {
    const int64_t gap = imu[i].t_ns - imu[i - 1].t_ns;
    if (gap > max_gap_ns) {
      ++gaps;
      if (gap > largest) {
        largest = gap;
        largest_at = imu[i - 1].t_ns;
      }
    }
  }
  if (gaps > 0) {
    warnings.push_back(file + ": " + std::to_string(gaps) + " gap(s) in the IMU longer than " +
                       seconds_text(max_gap_ns) + ", the largest " + seconds_text(largest) + " after " +
                       std::to_string(largest_at) + " ns: no inertial prediction across them");
  }
  return warnings;
}

}  // namespace geoflow
