#include "mapping/two_view.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

Eigen::Matrix3d essential(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) { return skew(t) * R; }

// Mean of the angles of f1 to the epipolar plane of f2 and of f2 to that of f1 (sines, which
// equal the angles at inlier scale).
double epipolar_error(const Eigen::Matrix3d& E, const Eigen::Vector3d& f1, const Eigen::Vector3d& f2) {
  const Eigen::Vector3d n1 = E * f2;
  const Eigen::Vector3d n2 = E.transpose() * f1;
  const double a = n1.norm() > 0.0 ? std::abs(f1.dot(n1)) / (n1.norm() * f1.norm()) : 0.0;
  const double b = n2.norm() > 0.0 ? std::abs(f2.dot(n2)) / (n2.norm() * f2.norm()) : 0.0;
  return 0.5 * (a + b);
}

// Signed one-sided residual for the refinement (smooth).
double signed_error(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& f1,
                    const Eigen::Vector3d& f2) {
  const Eigen::Vector3d n = t.cross(R * f2);
  const double norm = n.norm();
  return norm > 1e-12 ? f1.dot(n) / norm : 0.0;
}

int count_inliers(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& f1,
                  const std::vector<Eigen::Vector3d>& f2, double threshold, std::vector<bool>* inliers) {
  int n = 0;
  if (inliers != nullptr) inliers->assign(f1.size(), false);
  for (std::size_t i = 0; i < f1.size(); ++i) {
    if (epipolar_error(E, f1[i], f2[i]) < threshold) {
      ++n;
      if (inliers != nullptr) (*inliers)[i] = true;
    }
  }
  return n;
}

// Essential matrix of >= 8 correspondences (linear, then projected onto the essential manifold).
std::optional<Eigen::Matrix3d> eight_point(const std::vector<Eigen::Vector3d>& f1,
                                           const std::vector<Eigen::Vector3d>& f2,
                                           const std::vector<int>& idx) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(idx.size()), 9);
  for (std::size_t r = 0; r < idx.size(); ++r) {
    const Eigen::Vector3d& a = f1[static_cast<std::size_t>(idx[r])];
    const Eigen::Vector3d& b = f2[static_cast<std::size_t>(idx[r])];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) A(static_cast<Eigen::Index>(r), 3 * i + j) = a(i) * b(j);
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd e = svd.matrixV().col(8);
  Eigen::Matrix3d E;
  E << e(0), e(1), e(2), e(3), e(4), e(5), e(6), e(7), e(8);
  if (!E.allFinite() || E.norm() < 1e-12) return std::nullopt;
  Eigen::JacobiSVD<Eigen::Matrix3d> s(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return s.matrixU() * Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal() * s.matrixV().transpose();
}

// The four (R, t) of an essential matrix.
std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> decompose(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> s(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = s.matrixU(), V = s.matrixV();
  if (U.determinant() < 0.0) U = -U;
  if (V.determinant() < 0.0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d R1 = U * W * V.transpose(), R2 = U * W.transpose() * V.transpose();
  const Eigen::Vector3d t = U.col(2);
  return {{R1, t}, {R1, -t}, {R2, t}, {R2, -t}};
}

int count_in_front(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const std::vector<Eigen::Vector3d>& f1,
                   const std::vector<Eigen::Vector3d>& f2, const std::vector<bool>& inliers) {
  const SE3 T(R, t);
  int n = 0;
  for (std::size_t i = 0; i < f1.size(); ++i) {
    if (!inliers[i]) continue;
    const std::optional<Eigen::Vector2d> d = two_view_depths(f1[i], f2[i], T);
    if (d && (*d)(0) > 0.0 && (*d)(1) > 0.0) ++n;
  }
  return n;
}

// Gauss-Newton (Levenberg-damped) on R Exp(dphi), t + B dt over the inliers.
void refine(const std::vector<Eigen::Vector3d>& f1, const std::vector<Eigen::Vector3d>& f2,
            const std::vector<bool>& inliers, int iterations, Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  auto cost = [&](const Eigen::Matrix3d& Rc, const Eigen::Vector3d& tc) {
    double c = 0.0;
    for (std::size_t i = 0; i < f1.size(); ++i) {
      if (inliers[i]) c += std::pow(signed_error(Rc, tc, f1[i], f2[i]), 2);
    }
    return c;
  };
  double lambda = 1e-4;
  double current = cost(*R, *t);
  for (int it = 0; it < iterations; ++it) {
    // Basis of the tangent plane of t.
    Eigen::Vector3d a = t->unitOrthogonal();
    Eigen::Vector3d b = t->cross(a).normalized();
    auto apply = [&](const Eigen::Matrix<double, 5, 1>& d, Eigen::Matrix3d* Rn, Eigen::Vector3d* tn) {
      *Rn = *R * so3_exp(d.head<3>());
      *tn = (*t + d(3) * a + d(4) * b).normalized();
    };
    Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
    constexpr double h = 1e-7;
    for (std::size_t i = 0; i < f1.size(); ++i) {
      if (!inliers[i]) continue;
      const double r = signed_error(*R, *t, f1[i], f2[i]);
      Eigen::Matrix<double, 1, 5> J;
      for (int k = 0; k < 5; ++k) {
        Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
        d(k) = h;
        Eigen::Matrix3d Rp, Rm;
        Eigen::Vector3d tp, tm;
        apply(d, &Rp, &tp);
        apply(-d, &Rm, &tm);
        J(k) = (signed_error(Rp, tp, f1[i], f2[i]) - signed_error(Rm, tm, f1[i], f2[i])) / (2.0 * h);
      }
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    bool improved = false;
    for (int tries = 0; tries < 5 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> Hd = H;
      Hd.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 5, 1> d = -Hd.ldlt().solve(g);
      if (!d.allFinite()) break;
      Eigen::Matrix3d Rn;
      Eigen::Vector3d tn;
      apply(d, &Rn, &tn);
      const double c = cost(Rn, tn);
      if (c < current) {
        *R = Rn;
        *t = tn;
        improved = d.norm() > 1e-10;
        current = c;
        lambda = std::max(1e-8, lambda * 0.1);
        if (!improved) return;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) return;
  }
}

}  // namespace

std::optional<Eigen::Vector2d> two_view_depths(const Eigen::Vector3d& f1, const Eigen::Vector3d& f2,
                                               const SE3& T_c1_c2) {
  // lambda1 f1 - lambda2 R f2 = t.
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = f1;
  A.col(1) = -(T_c1_c2.rotation() * f2);
  const Eigen::Matrix2d AtA = A.transpose() * A;
  if (std::abs(AtA.determinant()) < 1e-12 * AtA.trace() * AtA.trace()) return std::nullopt;
  return Eigen::Vector2d(AtA.ldlt().solve(A.transpose() * T_c1_c2.translation()));
}

RelativePose relative_pose_from_bearings(const std::vector<Eigen::Vector3d>& f1,
                                         const std::vector<Eigen::Vector3d>& f2,
                                         const RelativePoseOptions& options,
                                         const std::optional<Eigen::Matrix3d>& R_prior) {
  if (f1.size() != f2.size()) throw Error("relative_pose_from_bearings: bearing counts differ");
  RelativePose result;
  const int n = static_cast<int>(f1.size());
  if (n < 8) return result;
  std::vector<Eigen::Vector3d> a(f1.size()), b(f2.size());
  for (std::size_t i = 0; i < f1.size(); ++i) {
    if (!(f1[i].norm() > 0.0) || !(f2[i].norm() > 0.0)) {
      throw Error("relative_pose_from_bearings: zero bearing");
    }
    a[i] = f1[i].normalized();
    b[i] = f2[i].normalized();
  }

  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  const int sample_size = R_prior ? 2 : 8;
  int best_count = -1;
  Eigen::Matrix3d best_E = Eigen::Matrix3d::Zero();
  int iterations = options.max_iterations;
  for (int it = 0; it < iterations; ++it) {
    std::vector<int> idx;
    while (static_cast<int>(idx.size()) < sample_size) {
      const int k = pick(rng);
      if (std::find(idx.begin(), idx.end(), k) == idx.end()) idx.push_back(k);
    }
    std::optional<Eigen::Matrix3d> E;
    if (R_prior) {
      const Eigen::Vector3d na = a[static_cast<std::size_t>(idx[0])].cross(*R_prior * b[static_cast<std::size_t>(idx[0])]);
      const Eigen::Vector3d nb = a[static_cast<std::size_t>(idx[1])].cross(*R_prior * b[static_cast<std::size_t>(idx[1])]);
      const Eigen::Vector3d t = na.cross(nb);
      if (t.norm() > 1e-12) E = essential(*R_prior, t.normalized());
    } else {
      E = eight_point(a, b, idx);
    }
    if (!E) continue;
    const int count = count_inliers(*E, a, b, options.inlier_threshold_rad, nullptr);
    if (count > best_count) {
      best_count = count;
      best_E = *E;
      const double w = static_cast<double>(count) / n;
      const double p_fail = 1.0 - std::pow(w, sample_size);
      if (p_fail <= 0.0) break;
      const double needed = std::log(1.0 - options.confidence) / std::log(p_fail);
      if (std::isfinite(needed) && needed < iterations) iterations = static_cast<int>(needed) + 1;
    }
  }
  if (best_count < 8) return result;

  std::vector<bool> inliers;
  count_inliers(best_E, a, b, options.inlier_threshold_rad, &inliers);
  // The (R, t) with the most inliers in front of both views.
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  int best_front = -1;
  for (const auto& [Rc, tc] : decompose(best_E)) {
    const int front = count_in_front(Rc, tc, a, b, inliers);
    if (front > best_front) {
      best_front = front;
      R = Rc;
      t = tc;
    }
  }
  refine(a, b, inliers, options.refine_iterations, &R, &t);
  const Eigen::Matrix3d E = essential(R, t);
  result.num_inliers = count_inliers(E, a, b, options.inlier_threshold_rad, &inliers);
  // Refinement may not flip the sign of t, but check again on the final inliers.
  const int front = count_in_front(R, t, a, b, inliers);
  const int back = count_in_front(R, -t, a, b, inliers);
  if (back > front) t = -t;
  result.num_in_front = std::max(front, back);
  result.T_c1_c2 = SE3(R, t);
  result.inliers = inliers;
  std::vector<double> errors;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (inliers[i]) errors.push_back(epipolar_error(E, a[i], b[i]));
  }
  std::sort(errors.begin(), errors.end());
  result.median_error_rad = errors.empty() ? 0.0 : errors[errors.size() / 2];
  result.success = result.num_inliers >= 8 && 2 * result.num_in_front > result.num_inliers;
  return result;
}

}  // namespace geoflow
