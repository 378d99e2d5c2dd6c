#include "camera/pinhole_radtan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera_fixtures.h"
#include "common/error.h"

namespace geoflow {
namespace {

using namespace testing_cameras;

// project(unproject(uv)) == uv for every grid pixel of the image; returns the worst error.
double whole_image_round_trip(const PinholeRadtanCamera& cam, int* failures) {
  double worst = 0.0;
  *failures = 0;
  for (const Eigen::Vector2d& uv : image_grid(cam.width(), cam.height(), 8)) {
    Eigen::Vector3d bearing;
    Eigen::Vector2d back;
    if (!cam.unproject(uv, &bearing) || !cam.project(bearing, &back)) {
      ++*failures;
      continue;
    }
    EXPECT_NEAR(bearing.norm(), 1.0, 1e-14);
    EXPECT_GT(bearing.z(), 0.0);
    worst = std::max(worst, (back - uv).norm());
  }
  return worst;
}

TEST(PinholeRadtan, EurocRoundTripOverWholeImage) {
  int failures = 0;
  const double worst = whole_image_round_trip(euroc_cam0(), &failures);
  EXPECT_EQ(failures, 0);
  EXPECT_LT(worst, 1e-9);
}

TEST(PinholeRadtan, StrongDistortionRoundTripOverWholeImage) {
  const PinholeRadtanCamera cam = strong_radtan();
  // The corners really are strongly distorted: the ideal pinhole pixel is > 150 px away.
  Eigen::Vector3d corner;
  ASSERT_TRUE(cam.unproject(Eigen::Vector2d(-0.5, -0.5), &corner));
  const Eigen::Vector2d ideal(cam.fx() * corner.x() / corner.z() + cam.cx(),
                              cam.fy() * corner.y() / corner.z() + cam.cy());
  EXPECT_GT((ideal - Eigen::Vector2d(-0.5, -0.5)).norm(), 150.0);

  int failures = 0;
  const double worst = whole_image_round_trip(cam, &failures);
  EXPECT_EQ(failures, 0);
  EXPECT_LT(worst, 1e-9);
}

TEST(PinholeRadtan, UnprojectOfProjectGivesTheDirection) {
  std::mt19937_64 rng(7);
  for (const PinholeRadtanCamera& cam : {euroc_cam0(), strong_radtan()}) {
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d dir = random_direction(rng, cam.max_half_fov() * 0.999);
      const double depth = 0.2 + 20.0 * (i % 17) / 17.0;
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(depth * dir, &uv)) << dir.transpose();
      Eigen::Vector3d bearing;
      ASSERT_TRUE(cam.unproject(uv, &bearing)) << uv.transpose();
      EXPECT_LT((bearing - dir).norm(), 1e-11) << uv.transpose();
    }
  }
}

TEST(PinholeRadtan, KnownAnswers) {
  const PinholeRadtanCamera cam = euroc_cam0();
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.0, 0.0, 3.0), &uv));
  EXPECT_NEAR(uv.x(), 367.215, 1e-12);
  EXPECT_NEAR(uv.y(), 248.375, 1e-12);
  Eigen::Vector3d bearing;
  ASSERT_TRUE(cam.unproject(Eigen::Vector2d(367.215, 248.375), &bearing));
  EXPECT_LT((bearing - Eigen::Vector3d::UnitZ()).norm(), 1e-15);

  // x = 0.2, y = -0.1 by hand: r2 = 0.05, radial = 1 - 0.28340811*0.05 + 0.07395907*0.0025.
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.4, -0.2, 2.0), &uv));
  const double radial = 1.0 - 0.28340811 * 0.05 + 0.07395907 * 0.0025;
  const double xd = 0.2 * radial + 2 * 0.00019359 * (0.2 * -0.1) + 1.76187114e-05 * (0.05 + 2 * 0.04);
  const double yd = -0.1 * radial + 0.00019359 * (0.05 + 2 * 0.01) + 2 * 1.76187114e-05 * (0.2 * -0.1);
  EXPECT_NEAR(uv.x(), 458.654 * xd + 367.215, 1e-10);
  EXPECT_NEAR(uv.y(), 457.296 * yd + 248.375, 1e-10);
}

TEST(PinholeRadtan, WithoutDistortionIsThePinhole) {
  const PinholeRadtanCamera cam(640, 480, 500.0, 510.0, 320.0, 240.0);
  EXPECT_TRUE(cam.distortion().empty());
  EXPECT_TRUE(std::isinf(cam.fold_radius()));
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.3, -0.4, 2.0), &uv));
  EXPECT_NEAR(uv.x(), 500.0 * 0.15 + 320.0, 1e-12);
  EXPECT_NEAR(uv.y(), 510.0 * -0.2 + 240.0, 1e-12);
  // Corner angle of an undistorted pinhole is atan of its normalised radius (plus 1 px margin).
  const double corner = std::hypot(321.5 / 500.0, 241.5 / 510.0);
  EXPECT_NEAR(cam.max_half_fov(), std::atan(corner), 1e-9);
}

TEST(PinholeRadtan, ProjectionJacobianMatchesNumeric) {
  std::mt19937_64 rng(11);
  for (const PinholeRadtanCamera& cam : {euroc_cam0(), strong_radtan()}) {
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 300; ++i) points.push_back((0.3 + 0.05 * i) * random_direction(rng, cam.max_half_fov() * 0.99));
    // Near the optical axis and at the edge of the field of view.
    points.push_back(Eigen::Vector3d(1e-9, -2e-9, 1.0));
    points.push_back(Eigen::Vector3d(0.0, 0.0, 0.5));
    for (double phi : {0.0, 0.7, 2.0, -2.5}) points.push_back(4.0 * direction(cam.max_half_fov() * 0.999, phi));
    for (const Eigen::Vector3d& p : points) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.project(p, &uv, &J)) << p.transpose();
      const auto f = [&](const Eigen::Vector3d& q) {
        Eigen::Vector2d out;
        EXPECT_TRUE(cam.project(q, &out));
        return out;
      };
      const Eigen::Matrix<double, 2, 3> Jn = numeric_jacobian<3>(f, p, 1e-6 * p.norm());
      EXPECT_LT(relative_difference(J, Jn), 1e-7) << "p = " << p.transpose() << "\nJ =\n" << J << "\nJn =\n" << Jn;
    }
  }
}

TEST(PinholeRadtan, DistortionJacobianMatchesNumeric) {
  const PinholeRadtanCamera cam = strong_radtan();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> coord(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d x(coord(rng), coord(rng));
    Eigen::Matrix2d J;
    cam.distort(x, &J);
    const auto f = [&](const Eigen::Vector2d& q) { return cam.distort(q); };
    const Eigen::Matrix2d Jn = numeric_jacobian<2>(f, x, 1e-6);
    EXPECT_LT((J - Jn).norm(), 1e-8);
  }
}

TEST(PinholeRadtan, RejectsPointsBehindOrOnTheImagePlane) {
  const PinholeRadtanCamera cam = euroc_cam0();
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.1, 0.1, 0.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.1, 0.1, -1.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.0, -1.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.0, 1e-12), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d::Zero(), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(NAN, 0.0, 1.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.0, INFINITY), &uv));
  Eigen::Vector3d bearing;
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(NAN, 3.0), &bearing));
}

TEST(PinholeRadtan, FieldOfViewMatchesTheImageCorners) {
  for (const PinholeRadtanCamera& cam : {euroc_cam0(), strong_radtan()}) {
    double corner_angle = 0.0;
    for (const Eigen::Vector2d& c : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(cam.width() - 0.5, -0.5),
                                     Eigen::Vector2d(-0.5, cam.height() - 0.5),
                                     Eigen::Vector2d(cam.width() - 0.5, cam.height() - 0.5)}) {
      Eigen::Vector3d b;
      ASSERT_TRUE(cam.unproject(c, &b));
      corner_angle = std::max(corner_angle, std::acos(b.z()));
    }
    // The farthest corner sets the field of view (within the one-pixel margin).
    EXPECT_GE(cam.max_half_fov(), corner_angle);
    EXPECT_LT(cam.max_half_fov(), corner_angle + 2.0 / cam.fx());
    // Just past it nothing projects.
    Eigen::Vector2d uv;
    for (double phi = -M_PI; phi < M_PI; phi += 0.1) {
      EXPECT_FALSE(cam.project(direction(cam.max_half_fov() + 1e-4, phi), &uv));
    }
  }
}

TEST(PinholeRadtan, DetectsWhereThePolynomialFoldsBack) {
  const PinholeRadtanCamera cam = folding_radtan();
  // r - 0.5 r^3 has zero slope at r = sqrt(2/3); its largest distorted radius is 0.5443.
  EXPECT_NEAR(cam.fold_radius(), std::sqrt(2.0 / 3.0), 1e-6);
  EXPECT_NEAR(cam.max_half_fov(), std::atan(std::sqrt(2.0 / 3.0)), 1e-6);
  const double max_rd = std::sqrt(2.0 / 3.0) * (1.0 - 0.5 * 2.0 / 3.0);
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam.project(Eigen::Vector3d(0.80, 0.0, 1.0), &uv));
  // r = 1.0 would land at r_d = 0.5, inside the image, on top of a point at r ~ 0.6: rejected.
  EXPECT_FALSE(cam.project(Eigen::Vector3d(1.0, 0.0, 1.0), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.9, 1.0), &uv));
  Eigen::Vector3d bearing;
  EXPECT_TRUE(cam.unproject(Eigen::Vector2d(319.5 + 300.0 * (max_rd - 0.01), 239.5), &bearing));
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(319.5 + 300.0 * (max_rd + 0.01), 239.5), &bearing));
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(-0.5, -0.5), &bearing));
  // Every pixel either round-trips or is rejected; none comes back wrong.
  int valid = 0;
  for (const Eigen::Vector2d& p : image_grid(cam.width(), cam.height(), 8)) {
    if (!cam.unproject(p, &bearing)) continue;
    ++valid;
    ASSERT_TRUE(cam.project(bearing, &uv));
    EXPECT_LT((uv - p).norm(), 1e-9);
  }
  EXPECT_GT(valid, 500);
}

TEST(PinholeRadtan, ConfiguredFieldOfViewLimitsProjection) {
  const PinholeRadtanCamera cam(752, 480, 458.654, 457.296, 367.215, 248.375,
                                {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}, deg(30.0));
  EXPECT_NEAR(cam.max_half_fov(), deg(30.0), 1e-12);
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam.project(direction(deg(29.9), 0.3), &uv));
  EXPECT_FALSE(cam.project(direction(deg(30.1), 0.3), &uv));
  Eigen::Vector3d bearing;
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(-0.5, -0.5), &bearing));
  EXPECT_THROW(PinholeRadtanCamera(752, 480, 458.0, 457.0, 367.0, 248.0, {}, deg(95.0)), Error);
}

TEST(PinholeRadtan, InImageBorders) {
  const PinholeRadtanCamera cam = euroc_cam0();
  EXPECT_TRUE(cam.in_image(Eigen::Vector2d(-0.5, -0.5)));
  EXPECT_TRUE(cam.in_image(Eigen::Vector2d(751.5, 479.5)));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(-0.51, 10.0)));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(10.0, 479.51)));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(751.6, 10.0)));
  EXPECT_TRUE(cam.in_image(Eigen::Vector2d(4.5, 4.5), 5.0));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(4.4, 100.0), 5.0));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(100.0, 474.6), 5.0));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(NAN, 100.0)));
}

TEST(PinholeRadtan, CloneAndAccessorsPreserveTheModel) {
  const PinholeRadtanCamera cam = strong_radtan();
  const std::unique_ptr<CameraModel> copy = cam.clone();
  EXPECT_EQ(copy->type_name(), "pinhole-radtan");
  EXPECT_EQ(copy->width(), 640);
  EXPECT_EQ(copy->height(), 480);
  EXPECT_EQ(copy->intrinsics(), (std::vector<double>{380.0, 378.0, 322.1, 236.7}));
  EXPECT_EQ(copy->distortion(), (std::vector<double>{-0.38, 0.16, 8e-4, -6e-4, -0.025}));
  EXPECT_EQ(copy->max_half_fov(), cam.max_half_fov());
  Eigen::Vector2d a, b;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.5, 0.3, 1.0), &a));
  ASSERT_TRUE(copy->project(Eigen::Vector3d(0.5, 0.3, 1.0), &b));
  EXPECT_EQ(a, b);
}

TEST(PinholeRadtan, ConstructorRejectsBadValues) {
  EXPECT_THROW(PinholeRadtanCamera(0, 480, 458.0, 457.0, 367.0, 248.0), Error);
  EXPECT_THROW(PinholeRadtanCamera(752, 480, -458.0, 457.0, 367.0, 248.0), Error);
  EXPECT_THROW(PinholeRadtanCamera(752, 480, 458.0, NAN, 367.0, 248.0), Error);
  EXPECT_THROW(PinholeRadtanCamera(752, 480, 458.0, 457.0, 367.0, 248.0, {0.1, 0.2, 0.3}), Error);
  EXPECT_THROW(PinholeRadtanCamera(752, 480, 458.0, 457.0, 367.0, 248.0, {0.1, INFINITY, 0.0, 0.0}), Error);
}

}  // namespace
}  // namespace geoflow
