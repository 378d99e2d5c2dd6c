#include "geometry/triangulation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

constexpr double kHalfPi = 1.57079632679489661923;

void check_inputs(const std::vector<SE3>& T_w_c, const std::vector<Eigen::Vector3d>& bearings_c) {
  if (T_w_c.size() != bearings_c.size()) {
    throw Error("triangulation: " + std::to_string(T_w_c.size()) + " poses but " +
                std::to_string(bearings_c.size()) + " bearings");
  }
  for (std::size_t i = 0; i < bearings_c.size(); ++i) {
    const double n = bearings_c[i].norm();
    if (!std::isfinite(n) || n <= 0.0) {
      throw Error("triangulation: bearing " + std::to_string(i) + " is zero or not finite");
    }
    if (!T_w_c[i].translation().allFinite() || !T_w_c[i].quaternion().coeffs().allFinite()) {
      throw Error("triangulation: pose " + std::to_string(i) + " is not finite");
    }
  }
}

// Two unit vectors spanning the plane orthogonal to unit f (the tangent plane of the sphere).
Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& f) {
  // Cross with the axis least aligned with f for a well-conditioned first tangent.
  Eigen::Index axis;
  f.cwiseAbs().minCoeff(&axis);
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = f.cross(e).normalized();
  B.col(1) = f.cross(B.col(0));
  return B;
}

struct View {
  Eigen::Matrix3d R_c_w;
  Eigen::Vector3d t_c_w;
  Eigen::Vector3d f;  // unit bearing in the camera
  Eigen::Matrix<double, 3, 2> B;
};

std::vector<View> make_views(const std::vector<SE3>& T_w_c, const std::vector<Eigen::Vector3d>& bearings_c) {
  std::vector<View> views;
  views.reserve(T_w_c.size());
  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    const SE3 T_c_w = T_w_c[i].inverse();
    View v;
    v.R_c_w = T_c_w.rotation();
    v.t_c_w = T_c_w.translation();
    v.f = bearings_c[i].normalized();
    v.B = tangent_basis(v.f);
    views.push_back(v);
  }
  return views;
}

// Stacked angular residuals r_i = B_i^T u_i (u_i the unit direction to X in camera i):
// each pair is the sine of the angle to the bearing, split on the tangent plane.
double angular_cost(const std::vector<View>& views, const Eigen::Vector3d& X) {
  double c = 0.0;
  for (const View& v : views) {
    const Eigen::Vector3d p = v.R_c_w * X + v.t_c_w;
    const double n = p.norm();
    if (!(n > 0.0)) return std::numeric_limits<double>::infinity();
    c += (v.B.transpose() * (p / n)).squaredNorm();
  }
  return c;
}

// Levenberg-Marquardt-damped Gauss-Newton on angular_cost; returns the iterations run.
int refine_point(const std::vector<View>& views, int max_iterations, Eigen::Vector3d* X) {
  double cost = angular_cost(views, *X);
  double lambda = 1e-6;
  int it = 0;
  for (; it < max_iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const View& v : views) {
      const Eigen::Vector3d p = v.R_c_w * *X + v.t_c_w;
      const double n = p.norm();
      const Eigen::Vector3d u = p / n;
      const Eigen::Vector2d r = v.B.transpose() * u;
      // d u / d p = (I - u u^T) / |p|,  d p / d X = R_c_w.
      const Eigen::Matrix<double, 2, 3> J =
          v.B.transpose() * ((Eigen::Matrix3d::Identity() - u * u.transpose()) / n) * v.R_c_w;
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix3d A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      const Eigen::Vector3d delta = A.ldlt().solve(-g);
      if (!delta.allFinite()) break;
      const Eigen::Vector3d candidate = *X + delta;
      const double c = angular_cost(views, candidate);
      if (c <= cost) {
        const bool converged = delta.norm() <= 1e-12 * (1.0 + X->norm()) || cost - c <= 1e-20;
        *X = candidate;
        cost = c;
        lambda = std::max(lambda * 0.1, 1e-12);
        improved = true;
        if (converged) return it + 1;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return it;
}

}  // namespace

const char* to_string(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk: return "ok";
    case TriangulationStatus::kTooFewViews: return "too few views";
    case TriangulationStatus::kDegenerate: return "degenerate (parallel rays)";
    case TriangulationStatus::kBehindCamera: return "behind camera";
    case TriangulationStatus::kLargeError: return "large angular error";
    case TriangulationStatus::kLowParallax: return "low parallax";
  }
  return "unknown";
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 of |a x b| and a.b keeps full precision near 0 and pi (acos does not).
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

std::optional<Eigen::Vector3d> triangulate_midpoint(const std::vector<SE3>& T_w_c,
                                                    const std::vector<Eigen::Vector3d>& bearings_c) {
  check_inputs(T_w_c, bearings_c);
  if (T_w_c.size() < 2) return std::nullopt;
  // Minimise sum |(I - d d^T)(X - C)|^2 over X: (sum P_i) X = sum P_i C_i.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    const Eigen::Vector3d d = T_w_c[i].quaternion() * bearings_c[i].normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * T_w_c[i].translation();
  }
  // A's smallest eigenvalue grows with the square of the ray angles; parallel rays make it 0.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  const Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev[0] > 1e-12 * ev[2])) return std::nullopt;
  const Eigen::Vector3d X = eig.eigenvectors() * (eig.eigenvectors().transpose() * b).cwiseQuotient(ev);
  if (!X.allFinite()) return std::nullopt;
  return X;
}

std::optional<Eigen::Vector3d> triangulate_dlt(const std::vector<SE3>& T_w_c,
                                               const std::vector<Eigen::Vector3d>& bearings_c) {
  check_inputs(T_w_c, bearings_c);
  if (T_w_c.size() < 2) return std::nullopt;
  const std::vector<View> views = make_views(T_w_c, bearings_c);
  // Express X relative to the mean camera centre so the homogeneous system is well scaled.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const SE3& T : T_w_c) origin += T.translation();
  origin /= static_cast<double>(T_w_c.size());
  Eigen::MatrixXd M(2 * views.size(), 4);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const View& v = views[i];
    // B^T (R (Y + origin) + t) = 0: two independent rows of the cross-product constraint.
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = v.R_c_w;
    P.col(3) = v.R_c_w * origin + v.t_c_w;
    M.middleRows(2 * static_cast<Eigen::Index>(i), 2) = v.B.transpose() * P;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (!(std::abs(h[3]) > 1e-12 * h.head<3>().norm())) return std::nullopt;
  const Eigen::Vector3d X = h.head<3>() / h[3] + origin;
  if (!X.allFinite()) return std::nullopt;
  return X;
}

void measure_triangulation(const std::vector<SE3>& T_w_c, const std::vector<Eigen::Vector3d>& bearings_c,
                           const Eigen::Vector3d& point_w, TriangulationResult* result) {
  check_inputs(T_w_c, bearings_c);
  double max_err = 0.0, parallax = 0.0;
  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    const Eigen::Vector3d p_c = T_w_c[i].inverse() * point_w;
    max_err = std::max(max_err, p_c.norm() > 0.0 ? angle_between(bearings_c[i], p_c) : kHalfPi * 2.0);
    for (std::size_t j = i + 1; j < T_w_c.size(); ++j) {
      const Eigen::Vector3d ri = point_w - T_w_c[i].translation();
      const Eigen::Vector3d rj = point_w - T_w_c[j].translation();
      if (ri.norm() > 0.0 && rj.norm() > 0.0) parallax = std::max(parallax, angle_between(ri, rj));
    }
  }
  result->max_angular_error_rad = max_err;
  result->parallax_rad = parallax;
}

TriangulationResult triangulate_bearings(const std::vector<SE3>& T_w_c,
                                         const std::vector<Eigen::Vector3d>& bearings_c,
                                         const TriangulationOptions& options) {
  check_inputs(T_w_c, bearings_c);
  TriangulationResult result;
  if (T_w_c.size() < 2) {
    result.status = TriangulationStatus::kTooFewViews;
    return result;
  }
  const std::optional<Eigen::Vector3d> initial = triangulate_midpoint(T_w_c, bearings_c);
  if (!initial) {
    result.status = TriangulationStatus::kDegenerate;
    return result;
  }
  Eigen::Vector3d X = *initial;
  if (options.refine && options.max_iterations > 0) {
    const std::vector<View> views = make_views(T_w_c, bearings_c);
    // The angular residual also vanishes on the antipodal ray; refine only a point that is in
    // front of every bearing, else it could slide to a spurious minimum behind the cameras.
    bool in_front = true;
    for (const View& v : views) in_front = in_front && v.f.dot(v.R_c_w * X + v.t_c_w) > 0.0;
    if (in_front) result.iterations = refine_point(views, options.max_iterations, &X);
  }
  result.point_w = X;
  measure_triangulation(T_w_c, bearings_c, X, &result);

  if (!X.allFinite()) {
    result.status = TriangulationStatus::kDegenerate;
  } else if (result.max_angular_error_rad >= kHalfPi) {
    result.status = TriangulationStatus::kBehindCamera;
  } else if (result.max_angular_error_rad > options.max_angular_error_rad) {
    result.status = TriangulationStatus::kLargeError;
  } else if (result.parallax_rad < options.min_parallax_rad) {
    result.status = TriangulationStatus::kLowParallax;
  } else {
    result.status = TriangulationStatus::kOk;
  }
  result.success = result.status == TriangulationStatus::kOk;
  return result;
}

}  // namespace geoflow
