// Robust two-view checks on bearing vectors (any camera model, fisheye beyond 180 deg too):
// translation-only RANSAC when the rotation is known, and the 8-point essential matrix otherwise.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

namespace geoflow {

struct BearingRansacOptions {
  double threshold_rad = 0.5 * 3.14159265358979323846 / 180.0;  // symmetric plane angle
  int max_iterations = 200;
  double confidence = 0.999;  // adaptive stop once an outlier-free sample is this likely
};

struct BearingRansacResult {
  bool estimated = false;    // a model was found (enough pairs, non-degenerate sample)
  std::vector<bool> inlier;  // one per pair; all true when !estimated
  int num_inliers = 0;
  int iterations = 0;
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();  // essential matrix, f1^T E f2 = 0
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  // unit translation (known-rotation check only)
};

// Angle (radians) of f1 to the epipolar plane E f2 and of f2 to the plane E^T f1, averaged;
// works for any E (also one not decomposed into R, t). 0 when a plane normal vanishes (no
// evidence against the pair, e.g. a point along the baseline or no translation).
double symmetric_plane_angle(const Eigen::Matrix3d& E, const Eigen::Vector3d& f1,
                             const Eigen::Vector3d& f2);

// Pairs (f1[i] in view 1, f2[i] in view 2) with p_1 = R_1_2 p_2 + t: only the translation
// direction is unknown, so two pairs fix it (t is orthogonal to (R f2) x f1 of both). The
// winner is refined by least squares over its inliers. When the rotation alone explains about
// as many pairs (no visible translation), the pure-rotation model wins: t = 0, E = 0 and the
// inliers are the pairs with angle(f1, R f2) <= threshold. Needs >= min_pairs (>= 2) pairs.
BearingRansacResult ransac_translation_known_rotation(const std::vector<Eigen::Vector3d>& f1,
                                                      const std::vector<Eigen::Vector3d>& f2,
                                                      const Eigen::Matrix3d& R_1_2,
                                                      const BearingRansacOptions& options,
                                                      std::mt19937_64* rng, int min_pairs = 8);

// Rotation unknown: linear 8-point essential matrix on bearings (projected to singular values
// (1, 1, 0)), refined over the inliers. Needs >= max(8, min_pairs) pairs.
BearingRansacResult ransac_essential_eight_point(const std::vector<Eigen::Vector3d>& f1,
                                                 const std::vector<Eigen::Vector3d>& f2,
                                                 const BearingRansacOptions& options,
                                                 std::mt19937_64* rng, int min_pairs = 8);

}  // namespace geoflow
