#include "geometry/umeyama.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

// Relative size of the second singular value below which a centred point cloud counts as a
// line (or a point): the alignment's rotation about that line is then not determined.
constexpr double kCollinearRatio = 1e-9;

Eigen::Matrix3Xd to_matrix(const std::vector<Eigen::Vector3d>& points, const char* name) {
  Eigen::Matrix3Xd M(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw Error(std::string("Umeyama alignment: ") + name + " point " + std::to_string(i) +
                  " is not finite");
    }
    M.col(static_cast<Eigen::Index>(i)) = points[i];
  }
  return M;
}

// Singular values of the centred cloud, largest first.
Eigen::Vector3d spread(const Eigen::Matrix3Xd& M) {
  const Eigen::Matrix3Xd centred = M.colwise() - M.rowwise().mean();
  return Eigen::JacobiSVD<Eigen::Matrix3d>(centred * centred.transpose()).singularValues();
}

bool collinear(const Eigen::Vector3d& singular_values) {
  return singular_values[0] <= 0.0 || singular_values[1] <= kCollinearRatio * singular_values[0];
}

}  // namespace

AlignmentResult align_umeyama(const std::vector<Eigen::Vector3d>& source,
                              const std::vector<Eigen::Vector3d>& target, bool estimate_scale) {
  if (source.size() != target.size()) {
    throw Error("Umeyama alignment: " + std::to_string(source.size()) + " source points but " +
                std::to_string(target.size()) + " target points");
  }
  if (source.size() < 3) {
    throw Error("Umeyama alignment needs at least 3 point pairs, got " +
                std::to_string(source.size()));
  }
  const Eigen::Matrix3Xd src = to_matrix(source, "source");
  const Eigen::Matrix3Xd dst = to_matrix(target, "target");
  if (collinear(spread(src))) {
    throw Error("Umeyama alignment: the " + std::to_string(source.size()) +
                " source points are collinear or coincident; the rotation is undetermined");
  }
  if (collinear(spread(dst))) {
    throw Error("Umeyama alignment: the " + std::to_string(target.size()) +
                " target points are collinear or coincident; the rotation is undetermined");
  }

  const Eigen::Matrix4d M = Eigen::umeyama(src, dst, estimate_scale);
  AlignmentResult result;
  const Eigen::Matrix3d sR = M.topLeftCorner<3, 3>();
  // Column norms of s R all equal s; the determinant is s^3 > 0 (Umeyama picks det R = +1).
  const double scale = std::cbrt(sR.determinant());
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw Error("Umeyama alignment failed: non-positive scale");
  }
  result.transform.scale = estimate_scale ? scale : 1.0;
  result.transform.T_target_source = SE3(Eigen::Matrix3d(sR / scale), Eigen::Vector3d(M.topRightCorner<3, 1>()));

  double sum_sq = 0.0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    sum_sq += (target[i] - result.transform.apply(source[i])).squaredNorm();
  }
  result.rmse = std::sqrt(sum_sq / static_cast<double>(source.size()));
  return result;
}

}  // namespace geoflow
