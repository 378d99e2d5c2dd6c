#include "system/sensor_setup.h"

#include "common/error.h"

namespace geoflow {

std::string SensorSetup::mode_name() const {
  std::string name;
  switch (cameras) {
    case CameraSetup::kMonocular: name = "monocular"; break;
    case CameraSetup::kStereo: name = "stereo"; break;
    case CameraSetup::kMultiCamera: name = std::to_string(num_cameras) + "-camera"; break;
    case CameraSetup::kRgbd: name = "rgbd"; break;
  }
  return use_imu ? name + "-inertial" : name;
}

SensorSetup determine_sensor_setup(const Rig& rig, bool dataset_has_imu, bool dataset_has_depth,
                                   const SystemConfig& config) {
  if (rig.size() == 0) throw Error("system: the rig has no cameras");
  if (rig.size() > 16) throw Error("system: at most 16 cameras are supported, the rig has " + std::to_string(rig.size()));
  SensorSetup setup;
  setup.num_cameras = rig.size();
  setup.use_imu = dataset_has_imu && config.imu.use_imu;
  setup.use_depth = dataset_has_depth && config.depth.use_depth;
  for (std::size_t i = 0; i < rig.size(); ++i) {
    for (std::size_t j = i + 1; j < rig.size(); ++j) {
      // Both directions: a narrow camera may sit inside a wide one's view but not vice versa.
      if (rig.cameras_overlap(i, j) || rig.cameras_overlap(j, i)) setup.overlapping_pairs.emplace_back(i, j);
    }
  }
  if (setup.use_depth) {
    setup.cameras = CameraSetup::kRgbd;
  } else if (rig.size() == 1) {
    setup.cameras = CameraSetup::kMonocular;
  } else if (rig.size() == 2) {
    setup.cameras = CameraSetup::kStereo;
  } else {
    setup.cameras = CameraSetup::kMultiCamera;
  }
  return setup;
}

}  // namespace geoflow
