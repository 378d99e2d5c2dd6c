#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "features/feature_test_images.h"
#include "features/matcher.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

// Describing the extractor's own keypoints reproduces its orientations and descriptors.
TEST(OrbDescribe, ReproducesExtractedDescriptors) {
  const cv::Mat image = test::make_textured_image(640, 480, 11);
  OrbFrontend frontend;
  FeatureSet extracted;
  frontend.extract(image, cv::Mat(), &extracted);
  ASSERT_GT(extracted.size(), 300u);

  std::vector<Keypoint> keypoints = extracted.keypoints;
  for (Keypoint& kp : keypoints) kp.angle = -1.0f;  // describe must compute it
  cv::Mat descriptors;
  frontend.describe(image, &keypoints, &descriptors);
  ASSERT_EQ(keypoints.size(), extracted.size());
  ASSERT_EQ(descriptors.rows, static_cast<int>(extracted.size()));
  ASSERT_EQ(descriptors.cols, 32);
  int identical = 0;
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    EXPECT_EQ(keypoints[i].octave, extracted.keypoints[i].octave);
    EXPECT_NEAR(keypoints[i].angle, extracted.keypoints[i].angle, 1e-3);
    const int d = hamming_distance(descriptors.ptr<uint8_t>(static_cast<int>(i)),
                                   extracted.descriptors.ptr<uint8_t>(static_cast<int>(i)), 32);
    identical += d == 0 ? 1 : 0;
  }
  EXPECT_EQ(identical, static_cast<int>(keypoints.size()));
}

// Keypoints moved with the image (a shift, as optical flow would track them) get descriptors
// that match the originals; keypoints at the very border are described too.
TEST(OrbDescribe, TrackedKeypointsMatchAfterAShiftAndBordersAreKept) {
  const cv::Mat image = test::make_textured_image(640, 480, 12);
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 7, 0, 1, -4);
  cv::Mat shifted;
  cv::warpAffine(image, shifted, M, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  OrbFrontend frontend;
  FeatureSet extracted;
  frontend.extract(image, cv::Mat(), &extracted);
  std::vector<Keypoint> moved = extracted.keypoints;
  for (Keypoint& kp : moved) kp.uv += Eigen::Vector2f(7.0f, -4.0f);
  Keypoint corner;
  corner.uv = Eigen::Vector2f(0.0f, 479.0f);
  moved.push_back(corner);
  Keypoint coarse;
  coarse.uv = Eigen::Vector2f(320.0f, 240.0f);
  coarse.octave = 40;  // beyond the pyramid: clamped
  moved.push_back(coarse);
  cv::Mat descriptors;
  frontend.describe(shifted, &moved, &descriptors);
  ASSERT_EQ(descriptors.rows, static_cast<int>(moved.size()));
  EXPECT_EQ(moved.back().octave, 7);
  EXPECT_NEAR(moved.back().scale, std::pow(1.2f, 7.0f), 1e-4);

  // Level 0 shifts by whole pixels: near-identical descriptors. Coarser levels are resampled
  // at other sub-pixel phases: still well inside ORB's strict 50-bit match threshold.
  int close0 = 0, inside0 = 0, matchable = 0, inside = 0;
  for (std::size_t i = 0; i < extracted.size(); ++i) {
    const Eigen::Vector2f uv = moved[i].uv;
    // The shift brings reflected pixels in near two borders: only judge the interior.
    if (uv.x() < 60 || uv.y() > 480 - 60) continue;
    ++inside;
    const int d = hamming_distance(descriptors.ptr<uint8_t>(static_cast<int>(i)),
                                   extracted.descriptors.ptr<uint8_t>(static_cast<int>(i)), 32);
    matchable += d < 50 ? 1 : 0;
    if (moved[i].octave == 0) {
      ++inside0;
      close0 += d <= 10 ? 1 : 0;
    }
  }
  ASSERT_GT(inside0, 50);
  EXPECT_GT(close0, 0.95 * inside0);
  EXPECT_GT(matchable, 0.9 * inside);
  ASSERT_GT(inside, 200);
}

// One pass on one pyramid gives what extract() and describe() give one after the other, bit for
// bit: the keyframe builder describes its tracks and detects new corners that way.
TEST(OrbDescribe, ExtractAndDescribeEqualsTheTwoCalls) {
  const cv::Mat image = test::make_textured_image(640, 480, 13);
  cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(255));
  cv::circle(mask, cv::Point(300, 200), 90, cv::Scalar(0), cv::FILLED);
  OrbFrontend frontend;
  FeatureSet reference;
  frontend.extract(image, cv::Mat(), &reference);
  std::vector<Keypoint> given(reference.keypoints.begin(), reference.keypoints.begin() + 150);
  for (Keypoint& kp : given) kp.uv += Eigen::Vector2f(0.3f, -0.6f);  // off the detector's grid
  Keypoint corner;
  corner.uv = Eigen::Vector2f(639.0f, 0.0f);
  given.push_back(corner);
  Keypoint coarse;
  coarse.uv = Eigen::Vector2f(100.0f, 400.0f);
  coarse.octave = 30;
  given.push_back(coarse);

  FeatureSet alone;
  frontend.extract(image, mask, &alone);
  std::vector<Keypoint> described = given;
  cv::Mat described_descriptors;
  frontend.describe(image, &described, &described_descriptors);

  FeatureSet together;
  std::vector<Keypoint> both = given;
  cv::Mat both_descriptors;
  frontend.extract_and_describe(image, mask, &together, &both, &both_descriptors);

  ASSERT_EQ(together.size(), alone.size());
  ASSERT_GT(together.size(), 300u);
  for (std::size_t i = 0; i < alone.size(); ++i) {
    EXPECT_EQ(together.keypoints[i].uv, alone.keypoints[i].uv);
    EXPECT_EQ(together.keypoints[i].octave, alone.keypoints[i].octave);
    EXPECT_EQ(together.keypoints[i].angle, alone.keypoints[i].angle);
  }
  EXPECT_EQ(cv::norm(together.descriptors, alone.descriptors, cv::NORM_HAMMING), 0.0);
  ASSERT_EQ(both.size(), described.size());
  for (std::size_t i = 0; i < both.size(); ++i) {
    EXPECT_EQ(both[i].octave, described[i].octave);
    EXPECT_EQ(both[i].angle, described[i].angle);
  }
  EXPECT_EQ(both.back().octave, together.levels - 1);
  EXPECT_EQ(cv::norm(both_descriptors, described_descriptors, cv::NORM_HAMMING), 0.0);
}

TEST(OrbDescribe, EmptyInputAndBadImage) {
  OrbFrontend frontend;
  std::vector<Keypoint> none;
  cv::Mat descriptors;
  frontend.describe(test::make_textured_image(100, 100, 1), &none, &descriptors);
  EXPECT_EQ(descriptors.rows, 0);
  std::vector<Keypoint> one(1);
  EXPECT_THROW(frontend.describe(cv::Mat(), &one, &descriptors), Error);
  EXPECT_THROW(frontend.describe(cv::Mat(50, 50, CV_32F), &one, &descriptors), Error);
  EXPECT_THROW(frontend.describe(test::make_textured_image(100, 100, 1), nullptr, &descriptors),
               Error);
}

}  // namespace
}  // namespace geoflow
