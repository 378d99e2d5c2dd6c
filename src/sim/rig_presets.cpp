#include "sim/rig_presets.h"

#include <cmath>
#include <string>
#include <vector>

#include "camera/camera_factory.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

RigCamera rig_camera(int index, std::shared_ptr<CameraModel> model, double yaw, double pitch_up,
                     const Eigen::Vector3d& t_b_c) {
  RigCamera camera;
  camera.name = "cam" + std::to_string(index);
  camera.model = std::move(model);
  camera.T_b_c = SE3(camera_mount_rotation(yaw, pitch_up), t_b_c);
  return camera;
}

// EuRoC MAV cam0 and cam1 calibrations (752x480, radtan).
std::shared_ptr<CameraModel> euroc_cam0() {
  return make_camera_model("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215, 248.375},
                           {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}
std::shared_ptr<CameraModel> euroc_cam1() {
  return make_camera_model("pinhole-radtan", 752, 480, {457.587, 456.134, 379.999, 255.238},
                           {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05});
}

// Lever arms of the front stereo pair: 11 cm apart along camera x (body -y), ahead of the IMU.
const Eigen::Vector3d kStereoLeft(0.06, 0.055, 0.01);
const Eigen::Vector3d kStereoRight(0.06, -0.055, 0.01);

}  // namespace

Eigen::Matrix3d camera_mount_rotation(double yaw_rad, double pitch_up_rad) {
  // Forward mount: camera x = body -y (right), camera y = body -z (down), camera z = body x.
  Eigen::Matrix3d forward;
  forward.col(0) = -Eigen::Vector3d::UnitY();
  forward.col(1) = -Eigen::Vector3d::UnitZ();
  forward.col(2) = Eigen::Vector3d::UnitX();
  // Pitching the nose up is a negative rotation about body y (y points left).
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-pitch_up_rad, Eigen::Vector3d::UnitY()))
             .toRotationMatrix() *
         forward;
}

Rig make_mono_pinhole_rig() {
  Rig rig;
  rig.add_camera(rig_camera(0, euroc_cam0(), 0.0, 0.0, kStereoLeft));
  return rig;
}

Rig make_stereo_pinhole_rig() {
  Rig rig;
  rig.add_camera(rig_camera(0, euroc_cam0(), 0.0, 0.0, kStereoLeft));
  rig.add_camera(rig_camera(1, euroc_cam1(), 0.0, 0.0, kStereoRight));
  return rig;
}

Rig make_rig3_fisheye() {
  // 190 deg image circle: theta_d(95 deg) * fx = 315 px fits the 320 px half width.
  const double half_fov = 95.0 * kPi / 180.0;
  auto fisheye = [half_fov](double cx, double cy) {
    return make_camera_model("kannala-brandt", 640, 480, {190.0, 190.0, cx, cy},
                             {-0.01, 0.005, -0.001, 0.0002}, half_fov);
  };
  Rig rig;
  rig.add_camera(rig_camera(0, fisheye(319.5, 239.5), 0.0, 0.0, Eigen::Vector3d(0.08, 0.0, 0.02)));
  rig.add_camera(
      rig_camera(1, fisheye(320.3, 238.9), 0.5 * kPi, 0.0, Eigen::Vector3d(0.0, 0.08, 0.02)));
  rig.add_camera(
      rig_camera(2, fisheye(318.8, 240.2), -0.5 * kPi, 0.0, Eigen::Vector3d(0.0, -0.08, 0.02)));
  return rig;
}

Rig make_rig3_pinhole() {
  // fx = 376 / tan(55 deg): the 110 deg field of view spans the 752 px width.
  auto camera = [](double fx, double cx, double cy) {
    return make_camera_model("pinhole-radtan", 752, 480, {fx, fx * 1.001, cx, cy}, {-0.02, 0.002, 0.0002, -0.0001});
  };
  Rig rig;
  rig.add_camera(rig_camera(0, camera(263.3, 375.5, 239.5), 0.0, 0.0, Eigen::Vector3d(0.07, 0.0, 0.02)));
  rig.add_camera(rig_camera(1, camera(262.6, 376.2, 240.1), 0.5 * kPi, 0.0, Eigen::Vector3d(0.0, 0.07, 0.02)));
  rig.add_camera(rig_camera(2, camera(263.9, 374.8, 238.8), -0.5 * kPi, 0.0, Eigen::Vector3d(0.0, -0.07, 0.02)));
  return rig;
}

Rig make_rig5_pinhole() {
  auto camera = [](double fx, double cx, double cy) {
    return make_camera_model("pinhole-radtan", 720, 540, {fx, fx * 1.001, cx, cy},
                             {-0.04, 0.003, 0.0003, -0.0002});
  };
  Rig rig;
  rig.add_camera(rig_camera(0, camera(350.0, 359.5, 269.5), 0.0, 0.0, kStereoLeft));
  rig.add_camera(rig_camera(1, camera(351.2, 361.0, 268.4), 0.0, 0.0, kStereoRight));
  rig.add_camera(
      rig_camera(2, camera(349.1, 358.7, 270.8), 0.5 * kPi, 0.0, Eigen::Vector3d(0.0, 0.09, 0.0)));
  rig.add_camera(rig_camera(3, camera(350.6, 360.2, 269.9), -0.5 * kPi, 0.0,
                            Eigen::Vector3d(0.0, -0.09, 0.0)));
  rig.add_camera(
      rig_camera(4, camera(350.3, 359.9, 270.1), 0.0, 0.5 * kPi, Eigen::Vector3d(0.0, 0.0, 0.06)));
  return rig;
}

Rig make_kitti_stereo_rig() {
  auto camera = [] {
    return make_camera_model("pinhole-radtan", 1241, 376, {718.856, 718.856, 607.1928, 185.2157}, {});
  };
  Rig rig;
  rig.add_camera(rig_camera(0, camera(), 0.0, 0.0, Eigen::Vector3d(0.0, 0.27, 0.0)));
  rig.add_camera(rig_camera(1, camera(), 0.0, 0.0, Eigen::Vector3d(0.0, -0.27, 0.0)));
  return rig;
}

}  // namespace geoflow
