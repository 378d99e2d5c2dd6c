#include "geometry/triangulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotates unit vector f by `angle` about a random axis perpendicular to it.
Eigen::Vector3d perturb_bearing(const Eigen::Vector3d& f, double angle, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d axis = f.cross(Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized();
  return so3_exp(angle * axis) * f;
}

std::vector<Eigen::Vector3d> exact_bearings(const std::vector<SE3>& T_w_c, const Eigen::Vector3d& X) {
  std::vector<Eigen::Vector3d> out;
  for (const SE3& T : T_w_c) out.push_back((T.inverse() * X).normalized());
  return out;
}

std::vector<SE3> cameras_on_circle(int n, double radius) {
  std::vector<SE3> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    out.emplace_back(so3_exp(Eigen::Vector3d(0.1 * i, -0.2, 0.3 * i)),
                     Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), 0.1 * i));
  }
  return out;
}

TEST(Triangulation, TwoViewKnownAnswerAndParallax) {
  // Cameras at x = -1 and x = +1 (identity rotation), point at depth 4 straight between them.
  const std::vector<SE3> T_w_c = {SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-1, 0, 0)),
                                  SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0))};
  const Eigen::Vector3d X(0.0, 0.0, 4.0);
  const TriangulationResult r = triangulate_bearings(T_w_c, exact_bearings(T_w_c, X));
  ASSERT_TRUE(r.success) << to_string(r.status);
  EXPECT_LT((r.point_w - X).norm(), 1e-12);
  EXPECT_LT(r.max_angular_error_rad, 1e-12);
  EXPECT_NEAR(r.parallax_rad, 2.0 * std::atan(1.0 / 4.0), 1e-12);
}

TEST(Triangulation, LinearMethodsAreExactOnConsistentBearings) {
  const std::vector<SE3> T_w_c = cameras_on_circle(5, 2.0);
  const Eigen::Vector3d X(0.3, -0.5, 6.0);
  const auto f = exact_bearings(T_w_c, X);
  const auto mid = triangulate_midpoint(T_w_c, f);
  const auto dlt = triangulate_dlt(T_w_c, f);
  ASSERT_TRUE(mid && dlt);
  EXPECT_LT((*mid - X).norm(), 1e-10);
  EXPECT_LT((*dlt - X).norm(), 1e-10);
}

TEST(Triangulation, FisheyeBearingsBehindTheImagePlane) {
  // Bearings with z <= 0 in the camera: a 190-degree fisheye sees points beside and behind.
  const std::vector<SE3> T_w_c = {SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0)),
                                  SE3(so3_exp(Eigen::Vector3d(0, 0.3, 0)), Eigen::Vector3d(0.5, 0.0, 0.1)),
                                  SE3(so3_exp(Eigen::Vector3d(0.2, 0, 0)), Eigen::Vector3d(0.0, 0.4, -0.2))};
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(3.0, 0.5, -0.4), Eigen::Vector3d(2.0, -1.0, 0.0),
                                   Eigen::Vector3d(-0.5, 3.0, -1.5)}) {
    const auto f = exact_bearings(T_w_c, X);
    ASSERT_LE(f[0].z(), 0.0);
    const TriangulationResult r = triangulate_bearings(T_w_c, f);
    ASSERT_TRUE(r.success) << to_string(r.status);
    EXPECT_LT((r.point_w - X).norm(), 1e-10);
    const auto dlt = triangulate_dlt(T_w_c, f);
    ASSERT_TRUE(dlt.has_value());
    EXPECT_LT((*dlt - X).norm(), 1e-10);
  }
}

double sum_sq_angles(const std::vector<SE3>& T_w_c, const std::vector<Eigen::Vector3d>& f, const Eigen::Vector3d& X) {
  double c = 0.0;
  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    const double a = angle_between(f[i], T_w_c[i].inverse() * X);
    c += a * a;
  }
  return c;
}

TEST(Triangulation, RefinementReducesAngularErrorUnderNoise) {
  std::mt19937_64 rng(21);
  const std::vector<SE3> T_w_c = cameras_on_circle(4, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d X(0.2 * trial - 2.0, 0.5, 3.0 + 0.1 * trial);
    auto f = exact_bearings(T_w_c, X);
    for (auto& b : f) b = perturb_bearing(b, 2e-3, rng);
    TriangulationOptions linear_only;
    linear_only.refine = false;
    linear_only.max_angular_error_rad = 0.1;
    TriangulationOptions refined = linear_only;
    refined.refine = true;
    const TriangulationResult r0 = triangulate_bearings(T_w_c, f, linear_only);
    const TriangulationResult r1 = triangulate_bearings(T_w_c, f, refined);
    ASSERT_TRUE(r0.success && r1.success);
    EXPECT_GT(r1.iterations, 0);
    EXPECT_EQ(r0.iterations, 0);
    // A least-squares fit of 2 mrad noise cannot leave much more than the noise level.
    EXPECT_LT(r1.max_angular_error_rad, 4e-3);
    const double c0 = sum_sq_angles(T_w_c, f, r0.point_w), c1 = sum_sq_angles(T_w_c, f, r1.point_w);
    EXPECT_LE(c1, c0 * (1.0 + 1e-9));
    EXPECT_LT((r1.point_w - X).norm(), 0.5);
  }
}

TEST(Triangulation, RefinementFixesMidpointBiasWithUnequalDepths) {
  // The midpoint minimises distances, so a far camera dominates and the near camera's angular
  // error is large; the angular refinement balances them.
  std::mt19937_64 rng(23);
  const std::vector<SE3> T_w_c = {SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 9.5)),
                                  SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(8, 0, 0)),
                                  SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -9, 0))};
  int much_better = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d X(0.1 * trial, 0.0, 10.0);
    auto f = exact_bearings(T_w_c, X);
    for (auto& b : f) b = perturb_bearing(b, 1e-2, rng);
    TriangulationOptions opt;
    opt.max_angular_error_rad = 1.0;
    opt.refine = false;
    const TriangulationResult r0 = triangulate_bearings(T_w_c, f, opt);
    opt.refine = true;
    const TriangulationResult r1 = triangulate_bearings(T_w_c, f, opt);
    const double c0 = sum_sq_angles(T_w_c, f, r0.point_w), c1 = sum_sq_angles(T_w_c, f, r1.point_w);
    EXPECT_LE(c1, c0 * (1.0 + 1e-9));
    if (c1 < 0.5 * c0) ++much_better;
  }
  EXPECT_GE(much_better, 7);
}

TEST(Triangulation, RefinedPointIsALocalMinimumOfTheAngularCost) {
  std::mt19937_64 rng(22);
  const std::vector<SE3> T_w_c = cameras_on_circle(3, 1.0);
  const Eigen::Vector3d X(0.1, 0.2, 5.0);
  auto f = exact_bearings(T_w_c, X);
  for (auto& b : f) b = perturb_bearing(b, 5e-3, rng);
  TriangulationOptions opt;
  opt.max_angular_error_rad = 0.1;
  opt.max_iterations = 50;
  const TriangulationResult r = triangulate_bearings(T_w_c, f, opt);
  ASSERT_TRUE(r.success);
  auto cost = [&](const Eigen::Vector3d& P) {
    double c = 0.0;
    for (std::size_t i = 0; i < T_w_c.size(); ++i) {
      const double s = std::sin(angle_between(f[i], T_w_c[i].inverse() * P));
      c += s * s;
    }
    return c;
  };
  const double c0 = cost(r.point_w);
  for (int k = 0; k < 3; ++k) {
    for (double h : {-1e-4, 1e-4}) {
      Eigen::Vector3d P = r.point_w;
      P[k] += h;
      EXPECT_GE(cost(P), c0 - 1e-15);
    }
  }
}

TEST(Triangulation, PointBehindCamerasIsRejected) {
  const std::vector<SE3> T_w_c = {SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-1, 0, 0)),
                                  SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0))};
  auto f = exact_bearings(T_w_c, Eigen::Vector3d(0, 0, 4));
  for (auto& b : f) b = -b;  // the rays now diverge: their lines meet behind both cameras
  const TriangulationResult r = triangulate_bearings(T_w_c, f);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, TriangulationStatus::kBehindCamera);
}

TEST(Triangulation, ParallelRaysAreDegenerate) {
  // Same centre, same bearing: no baseline.
  const std::vector<SE3> T_w_c = {SE3(), SE3(so3_exp(Eigen::Vector3d(0, 0, 0.5)), Eigen::Vector3d::Zero())};
  const Eigen::Vector3d X(1, 2, 3);
  const TriangulationResult r = triangulate_bearings(T_w_c, exact_bearings(T_w_c, X));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, TriangulationStatus::kDegenerate);
  EXPECT_FALSE(triangulate_midpoint(T_w_c, exact_bearings(T_w_c, X)).has_value());
  // Two cameras with a baseline but identical bearings: the point is at infinity.
  const std::vector<SE3> shifted = {SE3(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0))};
  const std::vector<Eigen::Vector3d> same = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1)};
  EXPECT_EQ(triangulate_bearings(shifted, same).status, TriangulationStatus::kDegenerate);
  EXPECT_FALSE(triangulate_dlt(shifted, same).has_value());
}

TEST(Triangulation, TooFewViews) {
  const TriangulationResult r = triangulate_bearings({SE3()}, {Eigen::Vector3d(0, 0, 1)});
  EXPECT_EQ(r.status, TriangulationStatus::kTooFewViews);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(triangulate_bearings({}, {}).status, TriangulationStatus::kTooFewViews);
}

TEST(Triangulation, InconsistentBearingsGiveLargeError) {
  // Skew rays 1 m apart at 3 m depth cannot fit within 0.01 rad.
  const std::vector<SE3> T_w_c = {SE3(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0))};
  const std::vector<Eigen::Vector3d> f = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1.0 / 3.0, 1.0 / 3.0, 1).normalized()};
  const TriangulationResult r = triangulate_bearings(T_w_c, f);
  EXPECT_EQ(r.status, TriangulationStatus::kLargeError);
  EXPECT_GT(r.max_angular_error_rad, 0.01);
}

TEST(Triangulation, LowParallaxThreshold) {
  const std::vector<SE3> T_w_c = {SE3(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, 0, 0))};
  const Eigen::Vector3d X(0, 0, 10);  // parallax ~ 1 mrad
  TriangulationOptions opt;
  opt.min_parallax_rad = 0.01;
  const TriangulationResult r = triangulate_bearings(T_w_c, exact_bearings(T_w_c, X), opt);
  EXPECT_EQ(r.status, TriangulationStatus::kLowParallax);
  EXPECT_NEAR(r.parallax_rad, 1e-3, 1e-5);
  EXPECT_LT((r.point_w - X).norm(), 1e-6);  // the point itself is still right
}

TEST(Triangulation, NonUnitBearingsAreNormalised) {
  const std::vector<SE3> T_w_c = cameras_on_circle(3, 1.0);
  const Eigen::Vector3d X(-0.4, 0.7, 4.0);
  auto f = exact_bearings(T_w_c, X);
  f[0] *= 7.0;
  f[2] *= 0.01;
  const TriangulationResult r = triangulate_bearings(T_w_c, f);
  ASSERT_TRUE(r.success);
  EXPECT_LT((r.point_w - X).norm(), 1e-10);
}

TEST(Triangulation, BadInputThrows) {
  EXPECT_THROW(triangulate_bearings({SE3(), SE3()}, {Eigen::Vector3d(0, 0, 1)}), Error);
  EXPECT_THROW(triangulate_bearings({SE3(), SE3()}, {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero()}), Error);
  EXPECT_THROW(triangulate_dlt({SE3(), SE3()}, {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, NAN, 1)}), Error);
}

TEST(Triangulation, AngleBetweenIsAccurateAtTheExtremes) {
  EXPECT_NEAR(angle_between(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 1e-9, 0)), 1e-9, 1e-20);
  EXPECT_NEAR(angle_between(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 1e-9, 0)), kPi - 1e-9, 1e-15);
  EXPECT_NEAR(angle_between(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(0, 0, 0.5)), kPi / 2.0, 1e-15);
}

}  // namespace
}  // namespace geoflow
