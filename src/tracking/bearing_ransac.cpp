#include "tracking/bearing_ransac.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "geometry/so3.h"

// Hand-written: OpenCV's findEssentialMat takes pinhole pixels (it normalises by a focal
// length), so it cannot take bearings from a > 180 deg fisheye; opengv's relative-pose RANSAC
// would do, but these two small solvers keep the known-rotation case that the IMU enables.

namespace geoflow {
namespace {

double one_sided(const Eigen::Vector3d& f, const Eigen::Vector3d& normal) {
  const double nn = normal.norm() * f.norm();
  if (nn < 1e-15) return 0.0;
  return std::asin(std::min(1.0, std::abs(f.dot(normal)) / nn));
}

void check_pairs(const std::vector<Eigen::Vector3d>& f1, const std::vector<Eigen::Vector3d>& f2) {
  if (f1.size() != f2.size()) throw Error("bearing RANSAC: the two bearing lists differ in length");
}

// Number of hypotheses after which an all-inlier sample of size s was drawn with `confidence`.
int needed_iterations(double inlier_ratio, int s, double confidence, int cap) {
  if (inlier_ratio <= 0.0) return cap;
  const double good = std::pow(inlier_ratio, s);
  if (good >= 1.0 - 1e-12) return 1;
  const double n = std::log(1.0 - confidence) / std::log(1.0 - good);
  return static_cast<int>(std::min<double>(cap, std::ceil(n)));
}

// s distinct indices in [0, n).
void draw_sample(int n, int s, std::mt19937_64* rng, std::vector<int>* out) {
  out->clear();
  std::uniform_int_distribution<int> pick(0, n - 1);
  while (static_cast<int>(out->size()) < s) {
    const int i = pick(*rng);
    if (std::find(out->begin(), out->end(), i) == out->end()) out->push_back(i);
  }
}

int classify(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& f1,
             const std::vector<Eigen::Vector3d>& f2, double threshold, std::vector<bool>* inlier) {
  int count = 0;
  inlier->assign(f1.size(), false);
  for (std::size_t i = 0; i < f1.size(); ++i) {
    const bool in = symmetric_plane_angle(E, f1[i], f2[i]) <= threshold;
    (*inlier)[i] = in;
    count += in ? 1 : 0;
  }
  return count;
}

Eigen::Matrix3d project_to_essential(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal() * svd.matrixV().transpose();
}

// Least-squares E from pairs (rows kron(f1, f2)), smallest right singular vector.
bool linear_essential(const std::vector<Eigen::Vector3d>& f1,
                      const std::vector<Eigen::Vector3d>& f2, const std::vector<int>& idx,
                      Eigen::Matrix3d* E) {
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (int i : idx) {
    const Eigen::Vector3d a = f1[i].normalized(), b = f2[i].normalized();
    Eigen::Matrix<double, 9, 1> row;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) row(3 * r + c) = a(r) * b(c);
    }
    AtA += row * row.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(AtA);
  if (eig.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 9, 1> e = eig.eigenvectors().col(0);
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = e(3 * r + c);
  }
  *E = project_to_essential(M);
  return E->allFinite();
}

// Translation direction t minimising sum (t . n_i / |n_i|)^2 over the given pairs.
bool least_squares_translation(const std::vector<Eigen::Vector3d>& normals,
                               const std::vector<int>& idx, Eigen::Vector3d* t) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  int used = 0;
  for (int i : idx) {
    const double len = normals[i].norm();
    if (len < 1e-12) continue;
    const Eigen::Vector3d u = normals[i] / len;
    A += u * u.transpose();
    ++used;
  }
  if (used < 2) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (eig.info() != Eigen::Success) return false;
  *t = eig.eigenvectors().col(0).normalized();
  return t->allFinite();
}

// Pairs whose bearings agree after the rotation alone: angle(f1, R f2) <= threshold.
int rotation_only_inliers(const std::vector<Eigen::Vector3d>& f1,
                          const std::vector<Eigen::Vector3d>& f2, const Eigen::Matrix3d& R_1_2,
                          double threshold, std::vector<bool>* inlier) {
  int count = 0;
  inlier->assign(f1.size(), false);
  for (std::size_t i = 0; i < f1.size(); ++i) {
    const Eigen::Vector3d a = f1[i].normalized(), b = (R_1_2 * f2[i]).normalized();
    const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
    (*inlier)[i] = angle <= threshold;
    count += (*inlier)[i] ? 1 : 0;
  }
  return count;
}

}  // namespace

double symmetric_plane_angle(const Eigen::Matrix3d& E, const Eigen::Vector3d& f1,
                             const Eigen::Vector3d& f2) {
  return 0.5 * (one_sided(f1, E * f2) + one_sided(f2, E.transpose() * f1));
}

BearingRansacResult ransac_translation_known_rotation(const std::vector<Eigen::Vector3d>& f1,
                                                      const std::vector<Eigen::Vector3d>& f2,
                                                      const Eigen::Matrix3d& R_1_2,
                                                      const BearingRansacOptions& options,
                                                      std::mt19937_64* rng, int min_pairs) {
  check_pairs(f1, f2);
  const int n = static_cast<int>(f1.size());
  BearingRansacResult result;
  result.inlier.assign(f1.size(), true);
  result.num_inliers = n;
  if (n < std::max(2, min_pairs)) return result;

  // f1 . (t x R f2) = t . ((R f2) x f1): each pair constrains t to a plane with normal n_i.
  std::vector<Eigen::Vector3d> normals(f1.size());
  for (int i = 0; i < n; ++i) normals[i] = (R_1_2 * f2[i]).cross(f1[i]);

  int best = -1;
  Eigen::Vector3d best_t = Eigen::Vector3d::Zero();
  std::vector<bool> inl;
  std::vector<int> sample;
  int cap = options.max_iterations;
  int it = 0;
  for (; it < cap; ++it) {
    draw_sample(n, 2, rng, &sample);
    Eigen::Vector3d t = normals[sample[0]].cross(normals[sample[1]]);
    if (t.norm() < 1e-12) continue;
    t.normalize();
    const int count = classify(skew(t) * R_1_2, f1, f2, options.threshold_rad, &inl);
    if (count > best) {
      best = count;
      best_t = t;
      cap = std::min(cap, needed_iterations(static_cast<double>(count) / n, 2, options.confidence,
                                            options.max_iterations));
    }
  }
  result.iterations = it;
  if (best < 0) {
    // Every sample was degenerate (no translation is visible): judge by the rotation alone.
    result.estimated = true;
    result.num_inliers =
        rotation_only_inliers(f1, f2, R_1_2, options.threshold_rad, &result.inlier);
    return result;
  }
  // Refine over the inliers and re-classify (twice: the inlier set may grow).
  Eigen::Vector3d t = best_t;
  classify(skew(t) * R_1_2, f1, f2, options.threshold_rad, &inl);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> idx;
    for (int i = 0; i < n; ++i) {
      if (inl[i]) idx.push_back(i);
    }
    Eigen::Vector3d refined;
    if (!least_squares_translation(normals, idx, &refined)) break;
    std::vector<bool> inl2;
    const int count = classify(skew(refined) * R_1_2, f1, f2, options.threshold_rad, &inl2);
    if (count < best) break;
    best = count;
    t = refined;
    inl = inl2;
  }
  result.estimated = true;
  result.t = t;
  result.E = skew(t) * R_1_2;
  result.inlier = inl;
  result.num_inliers = best;

  // Model selection against pure rotation: without translation every direction t explains the
  // inliers, and the winner is the one that also explains a few outliers. When the rotation
  // alone explains about as many pairs, it is the model (GRIC-like, with a slack of a few).
  std::vector<bool> rot;
  const int rot_count = rotation_only_inliers(f1, f2, R_1_2, options.threshold_rad, &rot);
  const int slack = std::max(3, static_cast<int>(std::ceil(0.03 * n)));
  if (rot_count + slack >= best) {
    result.t.setZero();
    result.E.setZero();
    result.inlier = rot;
    result.num_inliers = rot_count;
  }
  return result;
}

BearingRansacResult ransac_essential_eight_point(const std::vector<Eigen::Vector3d>& f1,
                                                 const std::vector<Eigen::Vector3d>& f2,
                                                 const BearingRansacOptions& options,
                                                 std::mt19937_64* rng, int min_pairs) {
  check_pairs(f1, f2);
  const int n = static_cast<int>(f1.size());
  BearingRansacResult result;
  result.inlier.assign(f1.size(), true);
  result.num_inliers = n;
  if (n < std::max(8, min_pairs)) return result;

  int best = -1;
  Eigen::Matrix3d best_E = Eigen::Matrix3d::Zero();
  std::vector<bool> inl;
  std::vector<int> sample;
  int cap = options.max_iterations;
  int it = 0;
  for (; it < cap; ++it) {
    draw_sample(n, 8, rng, &sample);
    Eigen::Matrix3d E;
    if (!linear_essential(f1, f2, sample, &E)) continue;
    const int count = classify(E, f1, f2, options.threshold_rad, &inl);
    if (count > best) {
      best = count;
      best_E = E;
      cap = std::min(cap, needed_iterations(static_cast<double>(count) / n, 8, options.confidence,
                                            options.max_iterations));
    }
  }
  result.iterations = it;
  if (best < 0) return result;
  Eigen::Matrix3d E = best_E;
  classify(E, f1, f2, options.threshold_rad, &inl);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> idx;
    for (int i = 0; i < n; ++i) {
      if (inl[i]) idx.push_back(i);
    }
    if (idx.size() < 8) break;
    Eigen::Matrix3d refined;
    if (!linear_essential(f1, f2, idx, &refined)) break;
    std::vector<bool> inl2;
    const int count = classify(refined, f1, f2, options.threshold_rad, &inl2);
    if (count < best) break;
    best = count;
    E = refined;
    inl = inl2;
  }
  result.estimated = true;
  result.E = E;
  result.inlier = inl;
  result.num_inliers = best;
  return result;
}

}  // namespace geoflow
