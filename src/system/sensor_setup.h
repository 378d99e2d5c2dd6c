// Which sensors a run uses (cameras, overlapping pairs, depth, IMU) and the resulting mode name:
// monocular(-inertial), stereo(-inertial), N-camera(-inertial), RGB-D(-inertial).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "camera/rig.h"
#include "io/config.h"

namespace geoflow {

enum class CameraSetup { kMonocular, kStereo, kMultiCamera, kRgbd };

struct SensorSetup {
  CameraSetup cameras = CameraSetup::kMonocular;
  std::size_t num_cameras = 0;
  bool use_imu = false;    // the dataset has an IMU and imu.use_imu is on
  bool use_depth = false;  // the dataset has depth and depth.use_depth is on
  // Camera pairs (i < j) whose images share scene: cross-camera triangulation and metric
  // initialisation from one frame are possible.
  std::vector<std::pair<std::size_t, std::size_t>> overlapping_pairs;

  // Scale is observable from one frame (overlapping cameras or depth); otherwise it comes from
  // the IMU (monocular-inertial, non-overlapping rigs) or stays arbitrary (monocular).
  bool metric_from_vision() const { return use_depth || !overlapping_pairs.empty(); }
  // "monocular-inertial", "stereo-inertial", "3-camera-inertial", "rgbd", ...
  std::string mode_name() const;
};

// Derives the setup from the rig and what the dataset carries. Throws Error for a rig without
// cameras or with more than 16.
SensorSetup determine_sensor_setup(const Rig& rig, bool dataset_has_imu, bool dataset_has_depth,
                                   const SystemConfig& config);

}  // namespace geoflow
