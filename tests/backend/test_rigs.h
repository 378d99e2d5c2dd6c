// Test helper: a small three-camera rig (one pinhole-radtan, two Kannala-Brandt fisheyes) built
// inside the tests, and random poses / points visible from a given camera.
#pragma once

#include <Eigen/Core>
#include <random>

#include "camera/camera_factory.h"
#include "camera/rig.h"
#include "geometry/se3.h"
#include "geometry/so3.h"

namespace geoflow::test {

inline Rig make_mixed_test_rig() {
  Rig rig;
  // Body x forward, y left, z up; camera z forward, x right, y down.
  Eigen::Matrix3d R_b_front;
  R_b_front << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d R_left = so3_exp(Eigen::Vector3d(0, 0, M_PI / 2)) * R_b_front;
  const Eigen::Matrix3d R_right = so3_exp(Eigen::Vector3d(0, 0, -M_PI / 2)) * R_b_front;
  rig.add_camera(
      {"cam0",
       make_camera_model("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215, 248.375},
                         {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}),
       SE3(R_b_front, Eigen::Vector3d(0.10, 0.0, 0.02))});
  rig.add_camera({"cam1",
                  make_camera_model("kannala-brandt", 640, 480, {190.0, 190.0, 319.5, 239.5},
                                    {0.01, -0.005, 0.001, -0.0002}),
                  SE3(R_left, Eigen::Vector3d(0.0, 0.08, 0.0))});
  rig.add_camera({"cam2",
                  make_camera_model("kannala-brandt", 640, 480, {190.0, 190.0, 319.5, 239.5},
                                    {0.01, -0.005, 0.001, -0.0002}),
                  SE3(R_right, Eigen::Vector3d(0.0, -0.08, 0.0))});
  return rig;
}

inline Vector6d random_tangent(std::mt19937_64& rng, double rho_scale, double phi_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 3; ++i) xi(i) = rho_scale * n(rng);
  for (int i = 3; i < 6; ++i) xi(i) = phi_scale * n(rng);
  return xi;
}

// A world point that camera k of the body at T_w_b sees inside its image, depth 1..6 m.
inline Eigen::Vector3d random_visible_point(const Rig& rig, std::size_t k, const SE3& T_w_b,
                                            std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const CameraModel& model = rig.model(k);
  for (;;) {
    const Eigen::Vector2d uv(20 + u(rng) * (model.width() - 40),
                             20 + u(rng) * (model.height() - 40));
    Eigen::Vector3d bearing;
    if (!model.unproject(uv, &bearing)) continue;
    if (bearing.z() < 0.2) continue;  // keep clear of the fisheye's rim
    const double depth = 1.0 + 5.0 * u(rng);
    return T_w_b * (rig.T_b_c(k) * (depth * bearing));
  }
}

}  // namespace geoflow::test
