#include "geometry/epipolar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/so3.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

SE3 test_pose() { return SE3(so3_exp(Eigen::Vector3d(0.05, -0.3, 0.1)), Eigen::Vector3d(0.4, -0.05, 0.1)); }

TEST(Epipolar, EssentialMatrixAnnihilatesConsistentBearings) {
  const SE3 T_c1_c2 = test_pose();
  const Eigen::Matrix3d E = essential_from_pose(T_c1_c2);
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p_c2(u(rng), u(rng), u(rng));  // any direction, fisheye-style
    const Eigen::Vector3d p_c1 = T_c1_c2 * p_c2;
    EXPECT_NEAR(p_c1.normalized().dot(E * p_c2.normalized()), 0.0, 1e-15);
  }
  // Rank 2 with two equal singular values |t|.
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(E).singularValues();
  EXPECT_NEAR(sv[0], T_c1_c2.translation().norm(), 1e-14);
  EXPECT_NEAR(sv[1], T_c1_c2.translation().norm(), 1e-14);
  EXPECT_NEAR(sv[2], 0.0, 1e-14);
}

TEST(Epipolar, ConsistentPointHasZeroError) {
  const SE3 T_c1_c2 = test_pose();
  for (const Eigen::Vector3d& p_c2 : {Eigen::Vector3d(0.3, 0.2, 4.0), Eigen::Vector3d(2.0, -1.0, -0.5),
                                      Eigen::Vector3d(-1.0, 0.1, 0.0)}) {
    const Eigen::Vector3d p_c1 = T_c1_c2 * p_c2;
    EXPECT_LT(epipolar_angle_error(p_c1, p_c2, T_c1_c2), 1e-15);
    EXPECT_LT(symmetric_epipolar_angle_error(p_c1, p_c2, T_c1_c2), 1e-15);
    EXPECT_TRUE(epipolar_consistent(p_c1, p_c2, T_c1_c2, 1e-9));
    EXPECT_TRUE(epipolar_consistent(p_c1, p_c2, T_c1_c2, 1e-9, true));
  }
}

TEST(Epipolar, PerturbedBearingGivesTheKnownAngle) {
  const SE3 T_c1_c2 = test_pose();
  const Eigen::Vector3d p_c2(0.3, 0.2, 4.0);
  const Eigen::Vector3d f1 = (T_c1_c2 * p_c2).normalized();
  // The epipolar plane's unit normal in camera 1; tilting f1 towards it by delta moves it
  // exactly delta out of the plane.
  const Eigen::Vector3d n = T_c1_c2.translation().cross(T_c1_c2.rotation() * p_c2).normalized();
  const Eigen::Vector3d axis = f1.cross(n).normalized();
  for (double delta : {1e-6, 1e-3, 0.02, 0.3, 1.2}) {
    const Eigen::Vector3d f1_bad = so3_exp(delta * axis) * f1;
    EXPECT_NEAR(epipolar_angle_error(f1_bad, p_c2, T_c1_c2), delta, 1e-12 * std::max(1.0, delta / 1e-6)) << delta;
    EXPECT_NEAR(epipolar_angle_error(-f1_bad, p_c2, T_c1_c2), delta, 1e-9);  // sign-blind by design
  }
  // Moving f1 within the plane keeps the error at zero.
  const Eigen::Vector3d f1_in_plane = so3_exp(0.2 * n) * f1;
  EXPECT_LT(epipolar_angle_error(f1_in_plane, p_c2, T_c1_c2), 1e-14);
}

TEST(Epipolar, RightAngleOffPlane) {
  // Baseline along x, f2 along z: the plane is x-z; f1 along y is pi/2 off it.
  const SE3 T(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(epipolar_angle_error(Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1), T), kPi / 2.0, 1e-15);
  EXPECT_NEAR(epipolar_angle_error(Eigen::Vector3d(0, 1, 1), Eigen::Vector3d(0, 0, 1), T), kPi / 4.0, 1e-15);
}

TEST(Epipolar, SymmetricErrorIsSymmetric) {
  const SE3 T_c1_c2 = test_pose();
  std::mt19937_64 rng(32);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d f1(n(rng), n(rng), n(rng)), f2(n(rng), n(rng), n(rng));
    EXPECT_NEAR(symmetric_epipolar_angle_error(f1, f2, T_c1_c2),
                symmetric_epipolar_angle_error(f2, f1, T_c1_c2.inverse()), 1e-14);
    const double e = symmetric_epipolar_angle_error(f1, f2, T_c1_c2);
    EXPECT_GE(e, 0.0);
    EXPECT_LE(e, kPi / 2.0);
  }
}

TEST(Epipolar, UndefinedPlaneGivesZero) {
  // Pure rotation: no baseline.
  const SE3 rot(so3_exp(Eigen::Vector3d(0, 0.2, 0)), Eigen::Vector3d::Zero());
  EXPECT_EQ(epipolar_angle_error(Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1), rot), 0.0);
  // Ray along the baseline.
  const SE3 T(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(epipolar_angle_error(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 2), T), 0.0);
}

TEST(Epipolar, InFrontCheckRejectsDivergingRays) {
  const SE3 T(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0));
  const Eigen::Vector3d X(0.5, 0, 3);
  const Eigen::Vector3d f1 = X.normalized(), f2 = (T.inverse() * X).normalized();
  EXPECT_TRUE(epipolar_consistent(f1, f2, T, 1e-6, true));
  // Flipping both bearings keeps them on the epipolar plane but the rays now meet behind.
  EXPECT_TRUE(epipolar_consistent(-f1, -f2, T, 1e-6, false));
  EXPECT_FALSE(epipolar_consistent(-f1, -f2, T, 1e-6, true));
  // A large off-plane error fails regardless.
  EXPECT_FALSE(epipolar_consistent(Eigen::Vector3d(0, 1, 0), f2, T, 0.1));
}

}  // namespace
}  // namespace geoflow
