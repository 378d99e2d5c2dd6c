// Cameras and helpers shared by the camera tests: calibrations like real devices (EuRoC cam0,
// a T265-like fisheye, a 190-degree fisheye), random directions with explicit seeds, numeric Jacobians.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "camera/kannala_brandt.h"
#include "camera/pinhole_radtan.h"

namespace geoflow {
namespace testing_cameras {

inline double deg(double d) { return d * M_PI / 180.0; }

// EuRoC MAV cam0 (Kalibr calibration shipped with the dataset).
inline PinholeRadtanCamera euroc_cam0() {
  return PinholeRadtanCamera(752, 480, 458.654, 457.296, 367.215, 248.375,
                             {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}

// Wide lens with strong barrel distortion (corners move ~220 px) and k3, still one-to-one over
// the whole image.
inline PinholeRadtanCamera strong_radtan() {
  return PinholeRadtanCamera(640, 480, 380.0, 378.0, 322.1, 236.7, {-0.38, 0.16, 8e-4, -6e-4, -0.025});
}

// Pure k1 = -0.5: r_d = r - 0.5 r^3 folds back at r = sqrt(2/3), inside the image.
inline PinholeRadtanCamera folding_radtan() {
  return PinholeRadtanCamera(640, 480, 300.0, 300.0, 319.5, 239.5, {-0.5, 0.0, 0.0, 0.0});
}

// Intel RealSense T265-like (Kalibr equidistant calibration of the fisheye).
inline KannalaBrandtCamera t265_fisheye() {
  return KannalaBrandtCamera(848, 800, 286.0, 286.0, 424.0, 400.0, {-0.0110, 0.0479, -0.0447, 0.0085});
}

// 190-degree lens: its image circle (theta <= 95 deg, radius ~389 px) sits inside an 800x800 image.
inline KannalaBrandtCamera fisheye_190() {
  return KannalaBrandtCamera(800, 800, 226.0, 226.0, 399.5, 399.5, {0.02, -0.005, 0.001, 0.0}, deg(95.0));
}

// Unit direction at angle `theta` from +z with azimuth `phi`.
inline Eigen::Vector3d direction(double theta, double phi) {
  return Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
}

// Random direction with angle from +z uniform in solid angle within [0, max_theta].
inline Eigen::Vector3d random_direction(std::mt19937_64& rng, double max_theta) {
  std::uniform_real_distribution<double> cos_dist(std::cos(max_theta), 1.0);
  std::uniform_real_distribution<double> phi_dist(-M_PI, M_PI);
  return direction(std::acos(cos_dist(rng)), phi_dist(rng));
}

// Pixels every `step` px over the whole image, plus the last row/column and the outer pixel
// edges (-0.5 and size - 0.5), so the corners themselves are covered.
inline std::vector<Eigen::Vector2d> image_grid(int width, int height, int step) {
  const auto axis = [step](int size) {
    std::vector<double> values = {-0.5};
    for (int i = 0; i < size; i += step) values.push_back(i);
    values.push_back(size - 1);
    values.push_back(size - 0.5);
    return values;
  };
  std::vector<Eigen::Vector2d> grid;
  for (double v : axis(height)) {
    for (double u : axis(width)) grid.emplace_back(u, v);
  }
  return grid;
}

// Central-difference Jacobian of f: R^N -> R^2.
template <int N>
Eigen::Matrix<double, 2, N> numeric_jacobian(
    const std::function<Eigen::Vector2d(const Eigen::Matrix<double, N, 1>&)>& f,
    const Eigen::Matrix<double, N, 1>& x, double h) {
  Eigen::Matrix<double, 2, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    J.col(i) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

// Relative Frobenius difference, guarded for tiny matrices.
template <typename A, typename B>
double relative_difference(const A& a, const B& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

}  // namespace testing_cameras
}  // namespace geoflow
