#include "camera/kannala_brandt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera_fixtures.h"
#include "common/error.h"

namespace geoflow {
namespace {

using namespace testing_cameras;

TEST(KannalaBrandt, T265RoundTripOverWholeImage) {
  const KannalaBrandtCamera cam = t265_fisheye();
  double worst = 0.0;
  int failures = 0, behind = 0;
  for (const Eigen::Vector2d& uv : image_grid(cam.width(), cam.height(), 8)) {
    Eigen::Vector3d bearing;
    Eigen::Vector2d back;
    if (!cam.unproject(uv, &bearing) || !cam.project(bearing, &back)) {
      ++failures;
      continue;
    }
    EXPECT_NEAR(bearing.norm(), 1.0, 1e-14);
    if (bearing.z() < 0.0) ++behind;
    worst = std::max(worst, (back - uv).norm());
  }
  EXPECT_EQ(failures, 0);
  EXPECT_LT(worst, 1e-9);
  // Corners of this calibration reach past 90 degrees (~114 deg): z < 0 bearings exist.
  EXPECT_GT(behind, 0);
}

TEST(KannalaBrandt, Fisheye190RoundTripsInsideTheImageCircleOnly) {
  const KannalaBrandtCamera cam = fisheye_190();
  EXPECT_NEAR(cam.max_half_fov(), deg(95.0), 1e-12);
  const double circle = cam.max_theta_d();  // normalised radius of the image circle
  EXPECT_NEAR(circle, cam.theta_d(deg(95.0)), 1e-15);
  double worst = 0.0, widest = 0.0;
  int inside = 0, outside = 0, behind = 0;
  for (const Eigen::Vector2d& uv : image_grid(cam.width(), cam.height(), 8)) {
    const double td = std::hypot((uv.x() - cam.cx()) / cam.fx(), (uv.y() - cam.cy()) / cam.fy());
    Eigen::Vector3d bearing;
    const bool ok = cam.unproject(uv, &bearing);
    if (td < circle * (1.0 - 1e-6)) {
      ASSERT_TRUE(ok) << uv.transpose();
      Eigen::Vector2d back;
      ASSERT_TRUE(cam.project(bearing, &back)) << uv.transpose();
      worst = std::max(worst, (back - uv).norm());
      widest = std::max(widest, std::acos(bearing.z()));
      if (bearing.z() < 0.0) ++behind;
      ++inside;
    } else if (td > circle * (1.0 + 1e-6)) {
      EXPECT_FALSE(ok) << uv.transpose();
      ++outside;
    }
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(inside, 5000);
  EXPECT_GT(outside, 1000);
  EXPECT_GT(behind, 100);
  EXPECT_GT(widest, deg(94.0));
  EXPECT_LE(widest, deg(95.0));
}

TEST(KannalaBrandt, UnprojectOfProjectGivesTheDirectionIncludingBehind) {
  std::mt19937_64 rng(21);
  for (const KannalaBrandtCamera& cam : {t265_fisheye(), fisheye_190()}) {
    int behind = 0;
    for (int i = 0; i < 3000; ++i) {
      const Eigen::Vector3d dir = random_direction(rng, cam.max_half_fov() * 0.9999);
      if (dir.z() < 0.0) ++behind;
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project((0.1 + i % 13) * dir, &uv)) << dir.transpose();
      Eigen::Vector3d bearing;
      ASSERT_TRUE(cam.unproject(uv, &bearing)) << uv.transpose();
      EXPECT_LT((bearing - dir).norm(), 1e-11) << dir.transpose();
    }
    EXPECT_GT(behind, 30);
  }
}

TEST(KannalaBrandt, EquidistantKnownAnswers) {
  const KannalaBrandtCamera cam(640, 480, 200.0, 210.0, 320.0, 240.0, {0.0, 0.0, 0.0, 0.0}, deg(120.0));
  Eigen::Vector2d uv;
  // Image radius = f * theta: 90 deg to the right is at u = cx + fx pi/2.
  ASSERT_TRUE(cam.project(Eigen::Vector3d(2.0, 0.0, 0.0), &uv));
  EXPECT_NEAR(uv.x(), 320.0 + 200.0 * M_PI / 2.0, 1e-10);
  EXPECT_NEAR(uv.y(), 240.0, 1e-10);
  // 110 deg off the axis, towards the bottom-right corner (z < 0; the corners reach ~113 deg).
  ASSERT_TRUE(cam.project(3.0 * direction(deg(110.0), M_PI / 4.0), &uv));
  EXPECT_NEAR(uv.x(), 320.0 + 200.0 * deg(110.0) * std::sqrt(0.5), 1e-10);
  EXPECT_NEAR(uv.y(), 240.0 + 210.0 * deg(110.0) * std::sqrt(0.5), 1e-10);
  // The configured 120 deg is cut to the image border's ~113 deg.
  EXPECT_NEAR(cam.max_half_fov(), std::hypot(321.5 / 200.0, 241.5 / 210.0), 1e-9);
  EXPECT_FALSE(cam.project(direction(deg(115.0), M_PI / 4.0), &uv));
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.0, 0.0, 5.0), &uv));
  EXPECT_EQ(uv, Eigen::Vector2d(320.0, 240.0));
  Eigen::Vector3d bearing;
  ASSERT_TRUE(cam.unproject(Eigen::Vector2d(320.0, 240.0), &bearing));
  EXPECT_EQ(bearing, Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(cam.unproject(Eigen::Vector2d(320.0 - 200.0 * deg(100.0), 240.0), &bearing));
  EXPECT_LT((bearing - direction(deg(100.0), M_PI)).norm(), 1e-12);
}

TEST(KannalaBrandt, ThetaDistortionKnownAnswer) {
  const KannalaBrandtCamera cam = t265_fisheye();
  const double t = 1.2, t2 = t * t;
  double slope;
  const double td = cam.theta_d(t, &slope);
  EXPECT_NEAR(td, t * (1 - 0.0110 * t2 + 0.0479 * t2 * t2 - 0.0447 * t2 * t2 * t2 + 0.0085 * t2 * t2 * t2 * t2), 1e-15);
  EXPECT_NEAR(slope, (cam.theta_d(t + 1e-6) - cam.theta_d(t - 1e-6)) / 2e-6, 1e-8);
  double back;
  ASSERT_TRUE(cam.theta_from_theta_d(td, &back));
  EXPECT_NEAR(back, t, 1e-12);
}

TEST(KannalaBrandt, ProjectionJacobianMatchesNumeric) {
  std::mt19937_64 rng(5);
  for (const KannalaBrandtCamera& cam : {t265_fisheye(), fisheye_190()}) {
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 300; ++i) points.push_back((0.3 + 0.05 * i) * random_direction(rng, cam.max_half_fov() * 0.99));
    // Close to and on the optical axis, where theta_d / r is 0/0.
    for (double ratio : {0.0, 1e-12, 1e-9, 1e-7, 1e-5, 1e-3}) {
      points.push_back(Eigen::Vector3d(ratio * 2.0, -ratio * 1.5, 2.5));
    }
    // At the edge of the field of view (behind the image plane for the 190-degree lens).
    for (double phi : {0.0, 1.0, 2.2, -0.4}) points.push_back(3.0 * direction(cam.max_half_fov() * 0.9995, phi));
    for (const Eigen::Vector3d& p : points) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.project(p, &uv, &J)) << p.transpose();
      const auto f = [&](const Eigen::Vector3d& q) {
        Eigen::Vector2d out;
        EXPECT_TRUE(cam.project(q, &out)) << q.transpose();
        return out;
      };
      const Eigen::Matrix<double, 2, 3> Jn = numeric_jacobian<3>(f, p, 1e-6 * p.norm());
      EXPECT_LT(relative_difference(J, Jn), 1e-7) << "p = " << p.transpose() << "\nJ =\n" << J << "\nJn =\n" << Jn;
    }
  }
}

TEST(KannalaBrandt, JacobianOnTheAxisIsThePinholeJacobian) {
  const KannalaBrandtCamera cam = t265_fisheye();
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.0, 0.0, 2.0), &uv, &J));
  Eigen::Matrix<double, 2, 3> expected;
  expected << 286.0 / 2.0, 0.0, 0.0, 0.0, 286.0 / 2.0, 0.0;
  EXPECT_LT((J - expected).norm(), 1e-12);
}

TEST(KannalaBrandt, RejectsPointsBeyondTheFieldOfView) {
  const KannalaBrandtCamera cam = fisheye_190();
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam.project(direction(deg(94.9), 0.3), &uv));
  EXPECT_FALSE(cam.project(direction(deg(95.1), 0.3), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.0, -1.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(1e-3, 0.0, -1.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d::Zero(), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, NAN, 1.0), &uv));
  Eigen::Vector3d bearing;
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(-0.5, -0.5), &bearing));  // outside the image circle
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(INFINITY, 3.0), &bearing));
}

TEST(KannalaBrandt, StopsWhereThePolynomialFoldsBack) {
  // theta_d = theta - 0.3 theta^3 peaks at theta = 1/sqrt(0.9) (60.4 deg).
  const KannalaBrandtCamera cam(1280, 1024, 300.0, 300.0, 639.5, 511.5, {-0.3, 0.0, 0.0, 0.0});
  const double fold = 1.0 / std::sqrt(0.9);
  EXPECT_NEAR(cam.monotonic_theta(), fold, 1e-9);
  EXPECT_NEAR(cam.max_half_fov(), fold, 1e-9);
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam.project(direction(fold - 1e-3, 0.2), &uv));
  EXPECT_FALSE(cam.project(direction(fold + 1e-3, 0.2), &uv));
  // Pixels past the largest theta_d (r > 300 * 0.7027 px from the centre) cannot be inverted.
  Eigen::Vector3d bearing;
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(639.5 + 300.0 * (cam.max_theta_d() + 1e-3), 511.5), &bearing));
  ASSERT_TRUE(cam.unproject(Eigen::Vector2d(639.5 + 300.0 * (cam.max_theta_d() - 1e-3), 511.5), &bearing));
  EXPECT_LT(std::acos(bearing.z()), fold);
}

TEST(KannalaBrandt, FieldOfViewFollowsTheImageBorderByDefault) {
  const KannalaBrandtCamera cam = t265_fisheye();
  double corner_angle = 0.0;
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(847.5, -0.5),
                                   Eigen::Vector2d(-0.5, 799.5), Eigen::Vector2d(847.5, 799.5)}) {
    Eigen::Vector3d b;
    ASSERT_TRUE(cam.unproject(c, &b));
    corner_angle = std::max(corner_angle, std::acos(b.z()));
  }
  EXPECT_GT(corner_angle, deg(110.0));
  EXPECT_GE(cam.max_half_fov(), corner_angle);
  EXPECT_LT(cam.max_half_fov(), corner_angle + 2.0 / 286.0);
}

TEST(KannalaBrandt, CloneAndAccessorsPreserveTheModel) {
  const KannalaBrandtCamera cam = fisheye_190();
  const std::unique_ptr<CameraModel> copy = cam.clone();
  EXPECT_EQ(copy->type_name(), "kannala-brandt");
  EXPECT_EQ(copy->intrinsics(), (std::vector<double>{226.0, 226.0, 399.5, 399.5}));
  EXPECT_EQ(copy->distortion(), (std::vector<double>{0.02, -0.005, 0.001, 0.0}));
  EXPECT_EQ(copy->max_half_fov(), cam.max_half_fov());
  Eigen::Vector2d a, b;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.5, 0.3, -0.01), &a));
  ASSERT_TRUE(copy->project(Eigen::Vector3d(0.5, 0.3, -0.01), &b));
  EXPECT_EQ(a, b);
}

TEST(KannalaBrandt, ConstructorRejectsBadValues) {
  EXPECT_THROW(KannalaBrandtCamera(848, 800, 286.0, 286.0, 424.0, 400.0, {0.0, 0.0, 0.0}), Error);
  EXPECT_THROW(KannalaBrandtCamera(848, 800, 286.0, 0.0, 424.0, 400.0, {0.0, 0.0, 0.0, 0.0}), Error);
  EXPECT_THROW(KannalaBrandtCamera(848, -1, 286.0, 286.0, 424.0, 400.0, {0.0, 0.0, 0.0, 0.0}), Error);
  EXPECT_THROW(KannalaBrandtCamera(848, 800, 286.0, 286.0, 424.0, 400.0, {0.0, NAN, 0.0, 0.0}), Error);
  EXPECT_THROW(KannalaBrandtCamera(848, 800, 286.0, 286.0, 424.0, 400.0, {0.0, 0.0, 0.0, 0.0}, 4.0), Error);
  EXPECT_THROW(KannalaBrandtCamera(848, 800, 286.0, 286.0, 424.0, 400.0, {0.0, 0.0, 0.0, 0.0}, -0.1), Error);
}

}  // namespace
}  // namespace geoflow
