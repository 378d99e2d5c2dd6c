#include "mapping/two_view.h"

#include <gtest/gtest.h>

#include <random>

#include "geometry/so3.h"
#include "geometry/triangulation.h"

namespace geoflow {
namespace {

struct TwoViewData {
  SE3 T_c1_c2;
  std::vector<Eigen::Vector3d> f1, f2;
  std::vector<bool> outlier;
};

// Points in front of camera 1 (within `half_fov` of its axis, 2-8 m), seen from camera 2 after
// a rotation and a translation; angular noise and a share of random outlier bearings.
TwoViewData make_data(uint64_t seed, int n, double noise_rad, double outliers, double half_fov,
                      bool planar) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(2.0, 8.0), unit(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  TwoViewData d;
  d.T_c1_c2 = SE3(so3_exp_quat(Eigen::Vector3d(0.05, -0.2, 0.1)), Eigen::Vector3d(0.3, -0.05, 0.1));
  const SE3 T_c2_c1 = d.T_c1_c2.inverse();
  auto noisy = [&](const Eigen::Vector3d& f) {
    return (f.normalized() + noise_rad * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
  };
  while (static_cast<int>(d.f1.size()) < n) {
    // A direction within half_fov of +z (for fisheye, half_fov > 90 degrees).
    const double theta = half_fov * std::sqrt(unit(rng)), phi = 6.283185307 * unit(rng);
    const Eigen::Vector3d dir(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    Eigen::Vector3d P = depth(rng) * dir;
    if (planar) P *= 4.0 / P.z();  // all on the plane z = 4
    if (!planar || P.z() > 0.0) {
      const Eigen::Vector3d p2 = T_c2_c1 * P;
      d.f1.push_back(noisy(P));
      d.f2.push_back(noisy(p2));
      d.outlier.push_back(unit(rng) < outliers);
      if (d.outlier.back()) d.f2.back() = Eigen::Vector3d(u(rng), u(rng), u(rng) + 1.5).normalized();
    }
  }
  return d;
}

void expect_pose(const RelativePose& r, const TwoViewData& d, double max_rot_deg, double max_dir_deg) {
  ASSERT_TRUE(r.success);
  const double rot = so3_log(Eigen::Matrix3d(d.T_c1_c2.rotation().transpose() * r.T_c1_c2.rotation())).norm();
  const double dir = angle_between(d.T_c1_c2.translation(), r.T_c1_c2.translation());
  EXPECT_LT(rot * 57.2958, max_rot_deg);
  EXPECT_LT(dir * 57.2958, max_dir_deg);
  EXPECT_NEAR(r.T_c1_c2.translation().norm(), 1.0, 1e-9);
  int wrong = 0;
  for (std::size_t i = 0; i < d.outlier.size(); ++i) wrong += (r.inliers[i] && d.outlier[i]) ? 1 : 0;
  EXPECT_LT(wrong, 0.02 * static_cast<double>(d.outlier.size()));
}

TEST(TwoViewTest, NoiseFreeEightPointIsExact) {
  const TwoViewData d = make_data(1, 60, 0.0, 0.0, 0.6, false);
  const RelativePose r = relative_pose_from_bearings(d.f1, d.f2);
  expect_pose(r, d, 1e-6, 1e-6);
  EXPECT_EQ(r.num_inliers, 60);
}

TEST(TwoViewTest, EightPointWithNoiseAndOutliers) {
  const TwoViewData d = make_data(2, 300, 0.001, 0.25, 0.6, false);
  const RelativePose r = relative_pose_from_bearings(d.f1, d.f2);
  expect_pose(r, d, 0.1, 1.0);
}

TEST(TwoViewTest, FisheyeBearingsBeyondNinetyDegrees) {
  const TwoViewData d = make_data(3, 300, 0.001, 0.2, 1.6, false);
  int behind = 0;
  for (const Eigen::Vector3d& f : d.f1) behind += f.z() < 0.0 ? 1 : 0;
  ASSERT_GT(behind, 10);
  expect_pose(relative_pose_from_bearings(d.f1, d.f2), d, 0.1, 1.0);
}

TEST(TwoViewTest, RotationPriorHandlesAPlanarScene) {
  const TwoViewData d = make_data(4, 300, 0.001, 0.2, 0.6, true);
  // A gyro rotation 0.3 degrees off: refined away.
  const Eigen::Matrix3d prior = d.T_c1_c2.rotation() * so3_exp(Eigen::Vector3d(0.005, 0.0, -0.003));
  expect_pose(relative_pose_from_bearings(d.f1, d.f2, RelativePoseOptions(), prior), d, 0.1, 1.5);
}

TEST(TwoViewTest, DepthsAndDegenerateInput) {
  const SE3 T(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0, 0));
  // Point (0, 0, 2) in camera 1 is (-1, 0, 2) in camera 2.
  const auto d = two_view_depths(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1, 0, 2).normalized(), T);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR((*d)(0), 2.0, 1e-12);
  EXPECT_NEAR((*d)(1), std::sqrt(5.0), 1e-12);
  EXPECT_FALSE(two_view_depths(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1), T).has_value());
  EXPECT_FALSE(relative_pose_from_bearings({Eigen::Vector3d::UnitZ()}, {Eigen::Vector3d::UnitZ()}).success);
}

}  // namespace
}  // namespace geoflow
