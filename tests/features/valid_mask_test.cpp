// Validity masks from camera models (fisheye image circle, pinhole frame) and ORB keeping to them.
#include "features/valid_mask.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "features/feature_test_images.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

// Equidistant fisheye (r = f theta) limited to theta <= 220/160 rad: an image circle of radius
// 220 px around the centre of a 640x480 image, so the corners and the top/bottom are invalid.
std::shared_ptr<CameraModel> fisheye_with_circle() {
  return make_camera_model("kannala-brandt", 640, 480, {160.0, 160.0, 319.5, 239.5},
                           {0.0, 0.0, 0.0, 0.0}, 220.0 / 160.0);
}

bool pixel_back_projects(const CameraModel& model, int u, int v) {
  if (u < 0 || v < 0 || u >= model.width() || v >= model.height()) return false;
  Eigen::Vector3d bearing;
  Eigen::Vector2d back;
  return model.unproject(Eigen::Vector2d(u, v), &bearing) && model.project(bearing, &back) &&
         (back - Eigen::Vector2d(u, v)).norm() < 0.5;
}

TEST(ValidMask, FisheyeImageCircleWithBorder) {
  const auto model = fisheye_with_circle();
  for (int border : {0, 10}) {
    const cv::Mat mask = make_valid_mask(*model, border);
    ASSERT_EQ(mask.type(), CV_8UC1);
    ASSERT_EQ(mask.cols, 640);
    ASSERT_EQ(mask.rows, 480);
    EXPECT_EQ(mask.at<uint8_t>(240, 320), 255);
    EXPECT_EQ(mask.at<uint8_t>(0, 0), 0);
    EXPECT_EQ(mask.at<uint8_t>(479, 639), 0);
    EXPECT_EQ(mask.at<uint8_t>(240, 639), 0);  // 320 px from the centre
    for (int v = 0; v < 480; v += 3) {
      for (int u = 0; u < 640; u += 3) {
        const double rho = std::hypot(u - 319.5, v - 239.5);
        const bool valid = mask.at<uint8_t>(v, u) != 0;
        if (rho + border * std::sqrt(2.0) < 219.0 && v >= border && v < 480 - border) {
          EXPECT_TRUE(valid) << u << "," << v;
        }
        if (rho + border > 221.0) {
          EXPECT_FALSE(valid) << u << "," << v;
        }
      }
    }
  }
}

TEST(ValidMask, EqualsTheDefinitionOnRandomPixels) {
  const auto model = fisheye_with_circle();
  const int border = 6;
  const cv::Mat mask = make_valid_mask(*model, border);
  std::mt19937_64 rng(12);
  std::uniform_int_distribution<int> u(0, 639), v(0, 479);
  int valid = 0, invalid = 0;
  for (int k = 0; k < 300; ++k) {
    const int pu = u(rng), pv = v(rng);
    bool expected = true;
    for (int dv = -border; dv <= border && expected; ++dv) {
      for (int du = -border; du <= border && expected; ++du) {
        expected = pixel_back_projects(*model, pu + du, pv + dv);
      }
    }
    EXPECT_EQ(mask.at<uint8_t>(pv, pu) != 0, expected) << pu << "," << pv;
    (expected ? valid : invalid)++;
  }
  EXPECT_GT(valid, 50);
  EXPECT_GT(invalid, 50);
}

TEST(ValidMask, PinholeIsAFrame) {
  const auto model =
      make_camera_model("pinhole-radtan", 120, 80, {100.0, 100.0, 59.5, 39.5}, {}, 0.0);
  const cv::Mat none = make_valid_mask(*model, 0);
  EXPECT_EQ(cv::countNonZero(none), 120 * 80);
  const cv::Mat framed = make_valid_mask(*model, 5);
  EXPECT_EQ(cv::countNonZero(framed), 110 * 70);
  EXPECT_EQ(cv::countNonZero(framed(cv::Rect(5, 5, 110, 70))), 110 * 70);
  EXPECT_THROW(make_valid_mask(*model, -1), Error);
}

TEST(ValidMask, OrbKeepsInsideTheFisheyeMask) {
  const auto model = fisheye_with_circle();
  const cv::Mat mask = make_valid_mask(*model, 8);
  // Texture everywhere, including outside the circle, so only the mask keeps keypoints out.
  const cv::Mat image = test::make_textured_image(640, 480, 19);
  const OrbFrontend orb;
  FeatureSet f;
  orb.extract(image, mask, &f);
  EXPECT_GT(f.size(), 450u);
  for (const Keypoint& kp : f.keypoints) {
    const int u = static_cast<int>(std::lround(kp.uv.x())),
              v = static_cast<int>(std::lround(kp.uv.y()));
    ASSERT_NE(mask.at<uint8_t>(v, u), 0) << kp.uv.transpose();
    EXPECT_LT((kp.uv.cast<double>() - Eigen::Vector2d(319.5, 239.5)).norm(), 213.0);
  }
}

}  // namespace
}  // namespace geoflow
