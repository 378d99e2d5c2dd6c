// Plausibility of IMU recordings: per-sample limits no real IMU exceeds, and how the IMU stream
// covers the images (gaps, a late start, an early end, no overlap at all).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "imu/imu_types.h"

namespace geoflow {

// Per axis. MEMS gyroscopes saturate at ~35 rad/s (2000 deg/s) and accelerometers at ~16-200 g:
// values beyond these are a unit mistake (deg/s, mg) or corrupt data, not motion.
constexpr double kMaxPlausibleGyroRadS = 100.0;
constexpr double kMaxPlausibleAccelMS2 = 2000.0;
// A gap in the IMU stream longer than this is reported (EuRoC: 5 ms between samples).
constexpr double kMaxImuGapS = 0.1;

// Throws InputError(file, ..., line) when a gyro or accelerometer axis is beyond the limits above.
void check_imu_sample(const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel, const std::string& file, int line);
void check_accelerometer_sample(const Eigen::Vector3d& accel, const std::string& file, int line);

// Warnings about how `imu` (read from `file`) covers the images' span [first_image_ns,
// last_image_ns]: no samples at all, gaps longer than kMaxImuGapS (the largest and the count), a
// start after the first image or an end before the last one by more than kMaxImuGapS. Throws
// InputError(file) when the IMU has samples but none inside the images' span (another clock).
std::vector<std::string> imu_coverage_warnings(const ImuSamples& imu, int64_t first_image_ns, int64_t last_image_ns,
                                               const std::string& file);

}  // namespace geoflow
