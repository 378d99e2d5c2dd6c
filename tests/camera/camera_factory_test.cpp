#include "camera/camera_factory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "camera/kannala_brandt.h"
#include "camera/pinhole_radtan.h"
#include "camera_fixtures.h"
#include "common/error.h"

namespace geoflow {
namespace {

using ::testing::HasSubstr;
using testing_cameras::deg;

const std::vector<double> kEurocIntrinsics = {458.654, 457.296, 367.215, 248.375};
const std::vector<double> kEurocDistortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
const std::vector<double> kT265Intrinsics = {286.0, 286.0, 424.0, 400.0};
const std::vector<double> kT265Distortion = {-0.0110, 0.0479, -0.0447, 0.0085};

// The message make_camera_model throws, or "" when it does not throw.
std::string factory_error(const std::string& type, int w, int h, const std::vector<double>& intr,
                          const std::vector<double>& dist, double max_half_fov = 0.0) {
  try {
    make_camera_model(type, w, h, intr, dist, max_half_fov);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(CameraFactory, BuildsBothModels) {
  const auto pinhole = make_camera_model("pinhole-radtan", 752, 480, kEurocIntrinsics, kEurocDistortion);
  ASSERT_NE(dynamic_cast<const PinholeRadtanCamera*>(pinhole.get()), nullptr);
  EXPECT_EQ(pinhole->type_name(), "pinhole-radtan");
  EXPECT_EQ(pinhole->width(), 752);
  EXPECT_EQ(pinhole->height(), 480);
  EXPECT_EQ(pinhole->intrinsics(), kEurocIntrinsics);
  EXPECT_EQ(pinhole->distortion(), kEurocDistortion);

  const auto fisheye = make_camera_model("kannala-brandt", 848, 800, kT265Intrinsics, kT265Distortion);
  ASSERT_NE(dynamic_cast<const KannalaBrandtCamera*>(fisheye.get()), nullptr);
  EXPECT_EQ(fisheye->type_name(), "kannala-brandt");
  EXPECT_EQ(fisheye->intrinsics(), kT265Intrinsics);
  EXPECT_EQ(fisheye->distortion(), kT265Distortion);

  // Pinhole without distortion and with k3.
  EXPECT_TRUE(make_camera_model("pinhole-radtan", 640, 480, {500, 500, 320, 240}, {})->distortion().empty());
  EXPECT_EQ(make_camera_model("pinhole-radtan", 640, 480, {500, 500, 320, 240}, {0.1, 0.01, 0, 0, -0.001})
                ->distortion()
                .size(),
            5u);
}

TEST(CameraFactory, RebuildsAnEquivalentModelFromItsOwnParameters) {
  const std::vector<std::shared_ptr<const CameraModel>> originals = {
      std::make_shared<PinholeRadtanCamera>(testing_cameras::strong_radtan()),
      std::make_shared<KannalaBrandtCamera>(testing_cameras::t265_fisheye())};
  for (const auto& original : originals) {
    const auto rebuilt = make_camera_model(original->type_name(), original->width(), original->height(),
                                           original->intrinsics(), original->distortion());
    EXPECT_EQ(rebuilt->max_half_fov(), original->max_half_fov());
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.3, -0.2, 1.0), Eigen::Vector3d(-1.0, 0.5, 0.8)}) {
      Eigen::Vector2d a, b;
      ASSERT_TRUE(original->project(p, &a));
      ASSERT_TRUE(rebuilt->project(p, &b));
      EXPECT_EQ(a, b);
    }
  }
}

TEST(CameraFactory, PassesTheFieldOfViewLimit) {
  const auto cam = make_camera_model("kannala-brandt", 800, 800, {226, 226, 399.5, 399.5},
                                     {0.02, -0.005, 0.001, 0.0}, deg(95.0));
  EXPECT_NEAR(cam->max_half_fov(), deg(95.0), 1e-12);
  EXPECT_EQ(camera_model_types(), (std::vector<std::string>{"pinhole-radtan", "kannala-brandt"}));
}

TEST(CameraFactory, RejectsUnknownType) {
  const std::string e = factory_error("fov", 752, 480, kEurocIntrinsics, {0.9});
  EXPECT_THAT(e, HasSubstr("unknown camera model type 'fov'"));
  EXPECT_THAT(e, HasSubstr("pinhole-radtan"));
  EXPECT_THAT(factory_error("pinhole", 752, 480, kEurocIntrinsics, {}), HasSubstr("unknown"));
  EXPECT_THAT(factory_error("", 752, 480, kEurocIntrinsics, {}), HasSubstr("unknown"));
}

TEST(CameraFactory, RejectsNonFiniteValuesNamingThem) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {nan, 457.0, 367.0, 248.0}, {}),
              HasSubstr("fx is not finite (nan)"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {458.0, inf, 367.0, 248.0}, {}),
              HasSubstr("fy is not finite (inf)"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, {286.0, 286.0, nan, 400.0}, kT265Distortion),
              HasSubstr("cx is not finite"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, {286.0, 286.0, 424.0, -inf}, kT265Distortion),
              HasSubstr("cy is not finite (-inf)"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, kEurocIntrinsics, {-0.28, nan, 0.0, 0.0}),
              HasSubstr("distortion coefficient k2 is not finite"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, kEurocIntrinsics, {-0.28, 0.07, 0.0, 0.0, inf}),
              HasSubstr("k3"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, kT265Intrinsics, {0.0, 0.0, 0.0, nan}),
              HasSubstr("distortion coefficient k4 is not finite"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, kT265Intrinsics, kT265Distortion, nan),
              HasSubstr("max_half_fov"));
}

TEST(CameraFactory, RejectsNonPositiveFocalLengthsAndSizes) {
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {-458.654, 457.296, 367.215, 248.375}, {}),
              HasSubstr("fx must be > 0, got -458.654"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, {286.0, 0.0, 424.0, 400.0}, kT265Distortion),
              HasSubstr("fy must be > 0, got 0"));
  EXPECT_THAT(factory_error("pinhole-radtan", 0, 480, kEurocIntrinsics, {}), HasSubstr("width"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, -480, kEurocIntrinsics, {}), HasSubstr("height"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, -480, kEurocIntrinsics, {}), HasSubstr("-480"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 0, kT265Intrinsics, kT265Distortion), HasSubstr("height"));
}

TEST(CameraFactory, RejectsPrincipalPointOutsideTheImage) {
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {458.654, 457.296, 3672.15, 248.375}, {}),
              HasSubstr("cx = 3672.15 is outside the image"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215, -600.0}, {}),
              HasSubstr("cy = -600 is outside"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {458.654, 457.296, 752.0, 240.0}, {}),
              HasSubstr("cx = 752 is outside the image (width 752, allowed -0.5 .. 751.5)"));
  // Off-centre (cropped sensor) is fine.
  EXPECT_EQ(factory_error("pinhole-radtan", 752, 480, {458.654, 457.296, 700.0, 30.0}, {}), "");
}

TEST(CameraFactory, RejectsWrongCoefficientCounts) {
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215}, {}),
              HasSubstr("expected 4 intrinsics (fx fy cx cy), got 3"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, {286, 286, 424, 400, 0.0}, kT265Distortion),
              HasSubstr("expected 4 intrinsics"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, kEurocIntrinsics, {-0.28, 0.07, 0.0}),
              HasSubstr("got 3"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, kEurocIntrinsics, {1, 2, 3, 4, 5, 6, 7, 8}),
              HasSubstr("got 8"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, kT265Intrinsics, {0.1, 0.2, 0.3, 0.4, 0.5}),
              HasSubstr("expected 4 distortion coefficients (k1 k2 k3 k4), got 5"));
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, kT265Intrinsics, {}), HasSubstr("got 0"));
}

TEST(CameraFactory, MessagesNameTheModel) {
  EXPECT_THAT(factory_error("kannala-brandt", 848, 800, {286.0, -1.0, 424.0, 400.0}, kT265Distortion),
              HasSubstr("kannala-brandt camera: fy"));
  EXPECT_THAT(factory_error("pinhole-radtan", 752, 480, {0.0, 457.0, 367.0, 248.0}, {}),
              HasSubstr("pinhole-radtan camera: fx"));
}

TEST(CameraFactory, DescribeGivesOneLineSummary) {
  const auto cam = make_camera_model("pinhole-radtan", 752, 480, kEurocIntrinsics, kEurocDistortion);
  const std::string line = describe(*cam);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_THAT(line, HasSubstr("pinhole-radtan 752x480 fx=458.654 fy=457.296 cx=367.215 cy=248.375"));
  EXPECT_THAT(line, HasSubstr("k1=-0.28340811 k2=0.07395907 p1=0.00019359 p2=1.76187114e-05"));
  EXPECT_THAT(line, HasSubstr("fov=107.99deg"));

  const auto fisheye = make_camera_model("kannala-brandt", 800, 800, {226, 226, 399.5, 399.5},
                                         {0.02, -0.005, 0.001, 0.0}, deg(95.0));
  EXPECT_THAT(describe(*fisheye),
              HasSubstr("kannala-brandt 800x800 fx=226 fy=226 cx=399.5 cy=399.5 k1=0.02 k2=-0.005 k3=0.001 k4=0 fov=190.00deg"));
  EXPECT_THAT(describe(*make_camera_model("pinhole-radtan", 640, 480, {500, 500, 320, 240}, {})),
              HasSubstr("no-distortion"));
}

}  // namespace
}  // namespace geoflow
