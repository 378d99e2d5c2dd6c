// Multi-view triangulation of one point from unit bearing vectors and camera poses T_w_c:
// linear solutions (midpoint least squares, DLT) and a Gauss-Newton refinement on angles.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "geometry/se3.h"

namespace geoflow {

// Bearings are directions in each camera frame, any length > 0 (normalised inside), any
// direction: fisheye bearings with z <= 0 are fine, nothing assumes a pinhole image plane.

struct TriangulationOptions {
  bool refine = true;                    // Gauss-Newton on the angular residuals after the linear step
  int max_iterations = 10;
  double max_angular_error_rad = 0.01;  // success needs every view's angular error below this
  double min_parallax_rad = 0.0;         // success needs the largest ray angle at the point >= this
};

enum class TriangulationStatus {
  kOk,
  kTooFewViews,    // fewer than 2 observations
  kDegenerate,     // all rays parallel (zero baseline or point at infinity): no finite solution
  kBehindCamera,   // the point lies more than 90 degrees away from some bearing
  kLargeError,     // some view's angular error exceeds options.max_angular_error_rad
  kLowParallax,    // the largest ray angle is below options.min_parallax_rad
};

const char* to_string(TriangulationStatus status);

struct TriangulationResult {
  Eigen::Vector3d point_w = Eigen::Vector3d::Zero();
  bool success = false;  // status == kOk
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  double max_angular_error_rad = 0.0;  // largest angle between a bearing and the direction to point_w
  double parallax_rad = 0.0;           // largest angle between two viewing rays at point_w
  int iterations = 0;                  // refinement iterations run
};

// Linear and refined triangulation. Throws geoflow::Error if the two vectors differ in size or
// a bearing is zero or not finite, or a pose is not finite (programming errors, not data).
TriangulationResult triangulate_bearings(const std::vector<SE3>& T_w_c,
                                         const std::vector<Eigen::Vector3d>& bearings_c,
                                         const TriangulationOptions& options = TriangulationOptions());

// The point minimising the summed squared perpendicular distances to the viewing rays (the
// midpoint for two views). Rays are lines: the result may lie behind a camera. nullopt when
// the rays are (numerically) parallel.
std::optional<Eigen::Vector3d> triangulate_midpoint(const std::vector<SE3>& T_w_c,
                                                    const std::vector<Eigen::Vector3d>& bearings_c);

// Homogeneous DLT: the null vector of the stacked constraints f x (R_c_w X + t_c_w) = 0.
// nullopt when the solution is at infinity.
std::optional<Eigen::Vector3d> triangulate_dlt(const std::vector<SE3>& T_w_c,
                                               const std::vector<Eigen::Vector3d>& bearings_c);

// Quality of a given point: fills max_angular_error_rad and parallax_rad (status untouched).
void measure_triangulation(const std::vector<SE3>& T_w_c, const std::vector<Eigen::Vector3d>& bearings_c,
                           const Eigen::Vector3d& point_w, TriangulationResult* result);

// Angle in [0, pi] between two non-zero vectors, accurate for small and large angles.
double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace geoflow
