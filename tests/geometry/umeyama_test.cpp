#include "geometry/umeyama.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

std::vector<Eigen::Vector3d> random_cloud(std::mt19937_64& rng, int n, double extent) {
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

Sim3Transform make_transform(double scale) {
  Sim3Transform S;
  S.T_target_source = SE3(so3_exp(Eigen::Vector3d(0.4, -1.1, 2.3)), Eigen::Vector3d(3.0, -1.5, 0.7));
  S.scale = scale;
  return S;
}

std::vector<Eigen::Vector3d> transformed(const Sim3Transform& S, const std::vector<Eigen::Vector3d>& pts) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts) out.push_back(S.apply(p));
  return out;
}

double cost(const Sim3Transform& S, const std::vector<Eigen::Vector3d>& src,
            const std::vector<Eigen::Vector3d>& dst) {
  double c = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) c += (dst[i] - S.apply(src[i])).squaredNorm();
  return c;
}

TEST(Umeyama, RecoversExactSe3) {
  std::mt19937_64 rng(1);
  const auto src = random_cloud(rng, 50, 5.0);
  const Sim3Transform truth = make_transform(1.0);
  const AlignmentResult r = align_umeyama(src, transformed(truth, src), false);
  EXPECT_LT((r.transform.T_target_source.matrix() - truth.T_target_source.matrix()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(r.transform.scale, 1.0);
  EXPECT_LT(r.rmse, 1e-12);
}

TEST(Umeyama, RecoversExactSim3) {
  std::mt19937_64 rng(2);
  const auto src = random_cloud(rng, 30, 2.0);
  const Sim3Transform truth = make_transform(1.3);
  const AlignmentResult r = align_umeyama(src, transformed(truth, src), true);
  EXPECT_NEAR(r.transform.scale, 1.3, 1e-12);
  EXPECT_LT((r.transform.T_target_source.matrix() - truth.T_target_source.matrix()).norm(), 1e-12);
  EXPECT_LT(r.rmse, 1e-12);
}

TEST(Umeyama, ThreePointsAreEnough) {
  const std::vector<Eigen::Vector3d> src = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}};
  const Sim3Transform truth = make_transform(0.5);
  const AlignmentResult r = align_umeyama(src, transformed(truth, src), true);
  EXPECT_NEAR(r.transform.scale, 0.5, 1e-12);
  EXPECT_LT((r.transform.T_target_source.matrix() - truth.T_target_source.matrix()).norm(), 1e-12);
}

TEST(Umeyama, Se3FitOfScaledDataKeepsUnitScale) {
  std::mt19937_64 rng(3);
  const auto src = random_cloud(rng, 40, 3.0);
  const auto dst = transformed(make_transform(2.0), src);
  const AlignmentResult se3 = align_umeyama(src, dst, false);
  const AlignmentResult sim3 = align_umeyama(src, dst, true);
  EXPECT_DOUBLE_EQ(se3.transform.scale, 1.0);
  EXPECT_GT(se3.rmse, 1.0);  // a unit-scale fit cannot explain a factor 2
  EXPECT_LT(sim3.rmse, 1e-12);
  // Rotation is still recovered by the SE(3) fit (the scale only affects the translation).
  EXPECT_LT((se3.transform.T_target_source.rotation() - make_transform(2.0).T_target_source.rotation()).norm(),
            1e-12);
}

TEST(Umeyama, NoisyFitIsLeastSquaresOptimal) {
  std::mt19937_64 rng(4);
  const auto src = random_cloud(rng, 200, 4.0);
  auto dst = transformed(make_transform(0.8), src);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (auto& p : dst) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  for (bool with_scale : {false, true}) {
    const AlignmentResult r = align_umeyama(src, dst, with_scale);
    const double c0 = cost(r.transform, src, dst);
    EXPECT_NEAR(std::sqrt(c0 / src.size()), r.rmse, 1e-12);
    // Any small perturbation of the 6 (7) parameters must not lower the cost.
    for (int i = 0; i < (with_scale ? 7 : 6); ++i) {
      for (double h : {-1e-4, 1e-4}) {
        Sim3Transform S = r.transform;
        if (i < 6) {
          Vector6d d = Vector6d::Zero();
          d[i] = h;
          S.T_target_source = SE3::exp(d) * S.T_target_source;
        } else {
          S.scale *= 1.0 + h;
        }
        EXPECT_GE(cost(S, src, dst), c0 - 1e-12) << "parameter " << i;
      }
    }
  }
}

TEST(Umeyama, ReflectedDataStillGivesProperRotation) {
  std::mt19937_64 rng(5);
  const auto src = random_cloud(rng, 20, 1.0);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.emplace_back(p.x(), p.y(), -p.z());
  const AlignmentResult r = align_umeyama(src, dst, true);
  EXPECT_NEAR(r.transform.T_target_source.rotation().determinant(), 1.0, 1e-12);
  EXPECT_GT(r.transform.scale, 0.0);
}

TEST(Umeyama, RejectsTooFewPoints) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_THROW(align_umeyama(two, two, false), Error);
  EXPECT_THROW(align_umeyama({}, {}, true), Error);
}

TEST(Umeyama, RejectsCollinearAndCoincidentPoints) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(0.5 * i, 1.0 + 0.5 * i, -0.25 * i);
  EXPECT_THROW(align_umeyama(line, line, false), Error);
  EXPECT_THROW(align_umeyama(line, line, true), Error);
  const std::vector<Eigen::Vector3d> same(5, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(align_umeyama(same, same, true), Error);
  // A good source matched against a collinear target is just as undetermined.
  std::mt19937_64 rng(6);
  const auto cloud = random_cloud(rng, 10, 1.0);
  EXPECT_THROW(align_umeyama(cloud, line, false), Error);
  try {
    align_umeyama(line, line, false);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos);
  }
}

TEST(Umeyama, RejectsSizeMismatchAndNonFinite) {
  std::mt19937_64 rng(7);
  auto a = random_cloud(rng, 10, 1.0);
  auto b = random_cloud(rng, 9, 1.0);
  EXPECT_THROW(align_umeyama(a, b, false), Error);
  b = a;
  b[3].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(align_umeyama(a, b, false), Error);
  b[3].y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(align_umeyama(b, a, true), Error);
}

}  // namespace
}  // namespace geoflow
