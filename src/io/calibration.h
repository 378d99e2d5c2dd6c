// Calibration files in and out: Kalibr camchain(-imucam) for N cameras, EuRoC camera and IMU
// sensor.yaml files, Kalibr imu.yaml. Readers validate everything and throw InputError.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "geometry/se3.h"
#include "imu/imu_types.h"

namespace geoflow {

// A rig plus the per-camera extras a Kalibr camchain carries beside the geometry.
struct RigCalibration {
  Rig rig;
  // Kalibr's timeshift_cam_imu per camera, in ns: t_imu = t_cam + shift. Read and kept, not
  // applied by the dataset readers (EuRoC and simulated data are already synchronized).
  std::vector<int64_t> timeshift_cam_imu_ns;
  std::vector<std::string> rostopics;  // "" where the file has none
};

// Kalibr camchain-imucam.yaml (or a plain camchain.yaml) with cameras cam0..camN-1.
// camera_model pinhole + distortion_model radtan -> "pinhole-radtan" (k1 k2 p1 p2 [k3]),
// equidistant -> "kannala-brandt" (k1..k4), none -> "pinhole-radtan" without distortion.
// T_cam_imu is T_c_b, so T_b_c = T_cam_imu^-1. A camchain without T_cam_imu (camera-only
// calibration) puts the body frame at cam0 and chains T_cn_cnm1; a warning says so.
// Unsupported models (omni, ds, eucm, fov, ...) and non-orthonormal rotations throw InputError.
Rig read_kalibr_camchain(const std::string& path);
RigCalibration read_kalibr_rig_calibration(const std::string& path);

// Writes cam0..camN-1 with T_cam_imu, T_cn_cnm1 (cam1 and later), intrinsics, distortion,
// resolution, and the extras when given. Every double is written so that it reads back exactly.
void write_kalibr_camchain(const std::string& path, const Rig& rig);
void write_kalibr_camchain(const std::string& path, const RigCalibration& calibration);

// EuRoC camK/sensor.yaml. T_BS is T_b_c (sensor -> body). distortion_model radial-tangential
// (also radtan, plumb_bob) or equidistant (also fisheye, kannala-brandt).
struct EurocCameraSensor {
  RigCamera camera;
  double rate_hz = 0.0;  // 0 when the file has no rate_hz
};
EurocCameraSensor read_euroc_camera_sensor(const std::string& path, const std::string& name);
RigCamera read_euroc_camera_yaml(const std::string& path, const std::string& name);
void write_euroc_camera_yaml(const std::string& path, const RigCamera& camera, double rate_hz);

// Kalibr imu.yaml (update_rate) or EuRoC imu0/sensor.yaml (rate_hz, T_BS) noise densities.
// Negative or NaN densities and a rate <= 0 throw InputError. A Kalibr result file that nests
// the values under `imu0:` is accepted too.
ImuNoise read_imu_yaml(const std::string& path);

// The same plus EuRoC's T_BS of the IMU (identity when absent): EuRoC expresses camera T_BS in
// a body frame B that need not be the IMU's, so T_imu_c = T_BS_imu^-1 * T_BS_cam.
struct ImuSensor {
  ImuNoise noise;
  SE3 T_B_S;
};
ImuSensor read_imu_sensor_yaml(const std::string& path);

// EuRoC-style imu0/sensor.yaml (identity T_BS, rate_hz and the four densities).
void write_euroc_imu_yaml(const std::string& path, const ImuNoise& noise);

// Checks a 4x4 homogeneous transform read from `file` at `key_path` (last row 0 0 0 1,
// orthonormal rotation with det +1: |R^T R - I| <= 1e-4, loose enough for
// hand-typed 4-digit values, tight enough to catch a wrong matrix) and returns it as an SE3 with the rotation
// re-orthonormalized. Throws InputError(file, key_path + ": ...", line).
SE3 se3_from_matrix_checked(const Eigen::Matrix4d& T, const std::string& file,
                            const std::string& key_path, int line);

}  // namespace geoflow
