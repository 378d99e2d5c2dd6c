// The rig calibration as a map file stores it (used by map_io.cpp only): written beside the
// fingerprint so a mismatch can say which camera and value differ.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "map/binary_stream.h"

namespace geoflow {
namespace map_io {

// One camera's calibration as saved.
struct CameraRecord {
  std::string name, type;
  int width = 0, height = 0;
  std::vector<double> intrinsics, distortion;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

std::vector<CameraRecord> rig_records(const Rig& rig);
// count, then per camera: name, model type, width, height, intrinsics, distortion, T_b_c.
void write_rig(ByteWriter& out, const Rig& rig);
std::vector<CameraRecord> read_rig(ByteReader& in);

// "2 cameras: cam0 pinhole-radtan 752x480, cam1 ..."
std::string describe_cameras(const std::vector<CameraRecord>& cameras);
// The first value (at the fingerprint's 1e-9 quantum) that differs between the calibration a
// map was saved with and a rig, in words.
std::string first_difference(const std::vector<CameraRecord>& saved, const std::vector<CameraRecord>& rig);
// The same, "" when the two agree to the fingerprint's quantum.
std::string record_difference(const std::vector<CameraRecord>& saved, const std::vector<CameraRecord>& rig);

}  // namespace map_io
}  // namespace geoflow
