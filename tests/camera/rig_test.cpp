#include "camera/rig.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera_fixtures.h"
#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

using ::testing::HasSubstr;
using namespace testing_cameras;

// Camera frame (x right, y down, z forward) expressed in the body frame (x forward, z up).
SE3 mount(const Eigen::Vector3d& x_axis, const Eigen::Vector3d& y_axis, const Eigen::Vector3d& t,
          const Eigen::Vector3d& tilt = Eigen::Vector3d::Zero()) {
  Eigen::Matrix3d R;
  R.col(0) = x_axis;
  R.col(1) = y_axis;
  R.col(2) = x_axis.cross(y_axis);
  return SE3(R * so3_exp(tilt), t);
}

// Front EuRoC pinhole, left T265-like fisheye, right 190-degree fisheye; slightly tilted mounts.
Rig make_rig3() {
  Rig rig;
  rig.add_camera({"front", std::make_shared<PinholeRadtanCamera>(euroc_cam0()),
                  mount(-Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.12, 0.01, 0.05),
                        Eigen::Vector3d(0.02, -0.03, 0.01))});
  rig.add_camera({"left", std::make_shared<KannalaBrandtCamera>(t265_fisheye()),
                  mount(Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.0, 0.09, 0.03),
                        Eigen::Vector3d(-0.05, 0.02, 0.04))});
  rig.add_camera({"right", std::make_shared<KannalaBrandtCamera>(fisheye_190()),
                  mount(-Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.0, -0.09, 0.03),
                        Eigen::Vector3d(0.03, 0.01, -0.02))});
  return rig;
}

SE3 random_pose(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return SE3(so3_exp(Eigen::Vector3d(n(rng), n(rng), n(rng))), Eigen::Vector3d(n(rng), n(rng), n(rng)) * 3.0);
}

// A world point that camera k of the body at T_w_b sees in its field of view, with its p_c.
Eigen::Vector3d visible_point(const Rig& rig, std::size_t k, const SE3& T_w_b, std::mt19937_64& rng,
                              Eigen::Vector3d* p_c) {
  std::uniform_real_distribution<double> depth(0.5, 10.0);
  *p_c = depth(rng) * random_direction(rng, rig.model(k).max_half_fov() * 0.98);
  return T_w_b * (rig.T_b_c(k) * *p_c);
}

TEST(Rig, ProjectMatchesTheCameraModelOfTheTransformedPoint) {
  const Rig rig = make_rig3();
  ASSERT_EQ(rig.size(), 3u);
  std::mt19937_64 rng(1);
  for (int i = 0; i < 300; ++i) {
    const SE3 T_w_b = random_pose(rng);
    const std::size_t k = i % 3;
    Eigen::Vector3d p_c;
    const Eigen::Vector3d P_w = visible_point(rig, k, T_w_b, rng, &p_c);
    Eigen::Vector2d uv, expected;
    ASSERT_TRUE(rig.project(k, T_w_b, P_w, &uv));
    ASSERT_TRUE(rig.model(k).project(p_c, &expected));
    EXPECT_LT((uv - expected).norm(), 1e-8);
  }
}

TEST(Rig, ProjectionJacobiansMatchNumericDifferentiation) {
  const Rig rig = make_rig3();
  std::mt19937_64 rng(2);
  int behind = 0;
  for (int i = 0; i < 300; ++i) {
    const SE3 T_w_b = random_pose(rng);
    const std::size_t k = i % 3;
    Eigen::Vector3d p_c;
    const Eigen::Vector3d P_w = visible_point(rig, k, T_w_b, rng, &p_c);
    if (p_c.z() < 0.0) ++behind;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J_pose;
    Eigen::Matrix<double, 2, 3> J_point;
    ASSERT_TRUE(rig.project(k, T_w_b, P_w, &uv, &J_pose, &J_point));

    const auto f_pose = [&](const Vector6d& delta) {
      Eigen::Vector2d out;
      EXPECT_TRUE(rig.project(k, T_w_b.boxplus(delta), P_w, &out));
      return out;
    };
    const auto f_point = [&](const Eigen::Vector3d& P) {
      Eigen::Vector2d out;
      EXPECT_TRUE(rig.project(k, T_w_b, P, &out));
      return out;
    };
    const Eigen::Matrix<double, 2, 6> Jn_pose = numeric_jacobian<6>(f_pose, Vector6d::Zero(), 1e-6);
    const Eigen::Matrix<double, 2, 3> Jn_point = numeric_jacobian<3>(f_point, P_w, 1e-6);
    EXPECT_LT(relative_difference(J_pose, Jn_pose), 1e-6) << "camera " << k << "\n" << J_pose << "\n" << Jn_pose;
    EXPECT_LT(relative_difference(J_point, Jn_point), 1e-6) << "camera " << k << "\n" << J_point << "\n" << Jn_point;
  }
  EXPECT_GT(behind, 5);  // the fisheyes' z < 0 region is covered too
}

TEST(Rig, JacobiansAreOptionalAndIndependent) {
  const Rig rig = make_rig3();
  std::mt19937_64 rng(3);
  const SE3 T_w_b = random_pose(rng);
  Eigen::Vector3d p_c;
  const Eigen::Vector3d P_w = visible_point(rig, 1, T_w_b, rng, &p_c);
  Eigen::Vector2d a, b, c;
  Eigen::Matrix<double, 2, 6> J_pose_only, J_pose_both;
  Eigen::Matrix<double, 2, 3> J_point_only, J_point_both;
  ASSERT_TRUE(rig.project(1, T_w_b, P_w, &a, &J_pose_only, nullptr));
  ASSERT_TRUE(rig.project(1, T_w_b, P_w, &b, nullptr, &J_point_only));
  ASSERT_TRUE(rig.project(1, T_w_b, P_w, &c, &J_pose_both, &J_point_both));
  EXPECT_EQ(a, c);
  EXPECT_EQ(b, c);
  EXPECT_EQ(J_pose_only, J_pose_both);
  EXPECT_EQ(J_point_only, J_point_both);
}

TEST(Rig, ProjectRejectsPointsTheModelRejects) {
  const Rig rig = make_rig3();
  const SE3 T_w_b = SE3::identity();
  Eigen::Vector2d uv;
  // Straight behind the front pinhole (body -x).
  EXPECT_FALSE(rig.project(0, T_w_b, Eigen::Vector3d(-5.0, 0.0, 0.0), &uv));
  // Body +x is in front of the front camera.
  EXPECT_TRUE(rig.project(0, T_w_b, Eigen::Vector3d(5.0, 0.0, 0.0), &uv));
  EXPECT_TRUE(rig.model(0).in_image(uv));
  // The right 190-degree fisheye looks along body -y; body +y is far outside its 95 deg.
  EXPECT_FALSE(rig.project(2, T_w_b, Eigen::Vector3d(0.0, 5.0, 0.0), &uv));
  EXPECT_THROW(rig.project(3, T_w_b, Eigen::Vector3d(5.0, 0.0, 0.0), &uv), std::out_of_range);
}

TEST(Rig, BearingInBodyPointsAtTheObservedPoint) {
  const Rig rig = make_rig3();
  std::mt19937_64 rng(4);
  for (int i = 0; i < 300; ++i) {
    const std::size_t k = i % 3;
    Eigen::Vector3d p_c;
    const Eigen::Vector3d P_b = visible_point(rig, k, SE3::identity(), rng, &p_c);
    Eigen::Vector2d uv;
    ASSERT_TRUE(rig.project(k, SE3::identity(), P_b, &uv));
    Eigen::Vector3d bearing_b;
    ASSERT_TRUE(rig.bearing_in_body(k, uv, &bearing_b));
    const Eigen::Vector3d expected = (P_b - rig.T_b_c(k).translation()).normalized();
    EXPECT_LT((bearing_b - expected).norm(), 1e-10);
  }
  Eigen::Vector3d bearing_b;
  EXPECT_FALSE(rig.bearing_in_body(2, Eigen::Vector2d(-0.5, -0.5), &bearing_b));  // outside the image circle
}

TEST(Rig, RelativeCameraPoseMapsBetweenCameraFrames) {
  const Rig rig = make_rig3();
  const Eigen::Vector3d p(0.3, -1.2, 2.5);
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      const Eigen::Vector3d expected = rig.T_b_c(i).inverse() * (rig.T_b_c(j) * p);
      EXPECT_LT((rig.T_ci_cj(i, j) * p - expected).norm(), 1e-12);
      // Chaining through the third camera gives the same pose.
      const std::size_t m = 3 - i - j < 3 ? 3 - i - j : 0;
      EXPECT_LT((rig.T_ci_cj(i, m) * rig.T_ci_cj(m, j)).boxminus(rig.T_ci_cj(i, j)).norm(), 1e-12);
    }
    EXPECT_LT(rig.T_ci_cj(i, i).log().norm(), 1e-12);
  }
}

TEST(Rig, BearingsOfOnePointSatisfyTheCrossViewEpipolarConstraint) {
  const Rig rig = make_rig3();
  std::mt19937_64 rng(6);
  int checked = 0, wrong_rejected = 0;
  Eigen::Vector3d previous_f1 = Eigen::Vector3d::Zero();
  // The front pinhole and the wide left fisheye share the front-left quadrant.
  for (int i = 0; i < 2000 && checked < 100; ++i) {
    Eigen::Vector3d p_c0;
    const Eigen::Vector3d P_b = visible_point(rig, 0, SE3::identity(), rng, &p_c0);
    Eigen::Vector2d uv0, uv1;
    if (!rig.project(0, SE3::identity(), P_b, &uv0) || !rig.model(0).in_image(uv0)) continue;
    if (!rig.project(1, SE3::identity(), P_b, &uv1) || !rig.model(1).in_image(uv1)) continue;
    Eigen::Vector3d f0, f1;
    ASSERT_TRUE(rig.model(0).unproject(uv0, &f0));
    ASSERT_TRUE(rig.model(1).unproject(uv1, &f1));
    const SE3 T_01 = rig.T_ci_cj(0, 1);
    const Eigen::Matrix3d E = skew(T_01.translation()) * T_01.rotation();
    EXPECT_LT(std::abs(f0.dot(E * f1)), 1e-10);
    // Pairing with the previous point's bearing (another point) violates it.
    if (checked > 0 && std::abs(f0.dot(E * previous_f1)) > 1e-4) ++wrong_rejected;
    previous_f1 = f1;
    ++checked;
  }
  EXPECT_GE(checked, 100);
  EXPECT_GE(wrong_rejected, 90);
}

TEST(Rig, CameraOverlap) {
  const Rig rig = make_rig3();
  // Front pinhole (54 deg half FOV) and the left fisheye (to 114 deg) share the front-left.
  EXPECT_TRUE(rig.cameras_overlap(0, 1));
  EXPECT_TRUE(rig.cameras_overlap(1, 0));
  // Two opposite fisheyes beyond 180 deg overlap at the front and back.
  EXPECT_TRUE(rig.cameras_overlap(1, 2));
  EXPECT_TRUE(rig.cameras_overlap(2, 1));
  EXPECT_TRUE(rig.cameras_overlap(0, 0));

  Rig opposite;
  const auto cam = std::make_shared<PinholeRadtanCamera>(euroc_cam0());
  opposite.add_camera({"front", cam, mount(-Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.1, 0, 0))});
  opposite.add_camera({"back", cam, mount(Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(-0.1, 0, 0))});
  opposite.add_camera({"stereo", cam, mount(-Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.1, -0.11, 0))});
  // Yawed 150 deg: 150 > 54 + 54 + margin, no overlap.
  opposite.add_camera({"rear-left", cam, mount(-Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, 0),
                                              Eigen::Vector3d(0.0, deg(150.0), 0.0))});
  EXPECT_FALSE(opposite.cameras_overlap(0, 1));
  EXPECT_FALSE(opposite.cameras_overlap(1, 0));
  EXPECT_TRUE(opposite.cameras_overlap(0, 2));
  EXPECT_TRUE(opposite.cameras_overlap(2, 0));
  EXPECT_FALSE(opposite.cameras_overlap(0, 3));
  EXPECT_FALSE(opposite.cameras_overlap(3, 0));
}

TEST(Rig, ValidatesCameras) {
  const auto cam = std::make_shared<PinholeRadtanCamera>(euroc_cam0());
  Rig rig;
  rig.add_camera({"cam0", cam, SE3::identity()});
  try {
    rig.add_camera({"cam0", cam, SE3::identity()});
    FAIL() << "duplicate name accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'cam0'"));
    EXPECT_THAT(e.what(), HasSubstr("already"));
  }
  try {
    rig.add_camera({"cam1", nullptr, SE3::identity()});
    FAIL() << "null model accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("null"));
  }
  SE3 bad;
  bad.translation() = Eigen::Vector3d(NAN, 0, 0);
  EXPECT_THROW(rig.add_camera({"cam2", cam, bad}), Error);
  EXPECT_EQ(rig.size(), 1u);
  EXPECT_THROW(Rig({{"a", cam, SE3()}, {"a", cam, SE3()}}), Error);
  const Rig two({{"a", cam, SE3()}, {"b", cam, SE3()}});
  EXPECT_EQ(two.size(), 2u);
  EXPECT_EQ(two.index_of("b"), 1u);
  EXPECT_THAT([&] { two.index_of("c"); }, ::testing::Throws<Error>());
  EXPECT_EQ(two.camera(1).name, "b");
}

}  // namespace
}  // namespace geoflow
