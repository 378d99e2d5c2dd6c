#include "features/orb/fast_corners.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "feature_test_images.h"

namespace geoflow {
namespace {

// cv::FAST on the region grown by FAST's radius: the reference the detector must equal.
std::vector<cv::KeyPoint> opencv_fast(const cv::Mat& image, const cv::Rect& region, int threshold) {
  const cv::Rect grown(region.x - 3, region.y - 3, region.width + 6, region.height + 6);
  std::vector<cv::KeyPoint> keypoints;
  cv::FAST(image(grown), keypoints, threshold, true);
  for (cv::KeyPoint& kp : keypoints) kp.pt += cv::Point2f(static_cast<float>(grown.x), static_cast<float>(grown.y));
  return keypoints;
}

// Same corners in the same order with the same responses.
void expect_same_as_opencv(const cv::Mat& image, const cv::Rect& region, int threshold) {
  SCOPED_TRACE("region " + std::to_string(region.x) + "," + std::to_string(region.y) + " " +
               std::to_string(region.width) + "x" + std::to_string(region.height) + ", threshold " +
               std::to_string(threshold));
  const std::vector<cv::KeyPoint> expected = opencv_fast(image, region, threshold);
  std::vector<FastCorner> corners;
  FastWorkspace workspace;
  detect_fast_corners(image, region, threshold, &corners, &workspace);
  ASSERT_EQ(corners.size(), expected.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    ASSERT_EQ(corners[i].x, static_cast<int>(expected[i].pt.x)) << "corner " << i;
    ASSERT_EQ(corners[i].y, static_cast<int>(expected[i].pt.y)) << "corner " << i;
    ASSERT_EQ(corners[i].response, expected[i].response) << "corner " << i;
  }
}

TEST(FastCorners, SameCornersOrderAndResponsesAsOpenCv) {
  const cv::Mat image = test::make_textured_image(400, 300, 7, 40);
  // Whole-image regions and cell-sized ones: widths below one 16-pixel block (scalar path),
  // exactly one or two blocks, and with a partial last block.
  const std::vector<cv::Rect> regions = {cv::Rect(3, 3, 394, 294), cv::Rect(16, 16, 368, 268),
                                         cv::Rect(40, 50, 8, 8),   cv::Rect(100, 60, 15, 31),
                                         cv::Rect(120, 90, 16, 16), cv::Rect(200, 100, 32, 32),
                                         cv::Rect(210, 150, 37, 29), cv::Rect(5, 200, 131, 3)};
  int corners_seen = 0;
  for (int threshold : {7, 12, 20, 40}) {
    for (const cv::Rect& region : regions) {
      expect_same_as_opencv(image, region, threshold);
      corners_seen += static_cast<int>(opencv_fast(image, region, threshold).size());
    }
  }
  EXPECT_GT(corners_seen, 500);  // the comparison is not between two empty lists
}

TEST(FastCorners, SameAsOpenCvOnARealImage) {
  const cv::Mat graf = cv::imread(test::opencv_doc_data("graf1.png"), cv::IMREAD_GRAYSCALE);
  if (graf.empty()) GTEST_SKIP() << "graf1.png not installed (Debian package opencv-doc)";
  for (int threshold : {7, 20}) {
    expect_same_as_opencv(graf, cv::Rect(16, 16, graf.cols - 32, graf.rows - 32), threshold);
  }
}

TEST(FastCorners, ScoreOfKnownPatterns) {
  cv::Mat image(21, 21, CV_8UC1, cv::Scalar(50));
  EXPECT_EQ(fast_score(image, 10, 10), 0);  // flat: no one-sided arc
  image.at<uint8_t>(10, 10) = 250;          // a bright dot: the whole circle is 200 darker
  EXPECT_EQ(fast_score(image, 10, 10), 200);
  // A bright half-plane x >= 10 seen from x = 9: 7 of the 16 circle pixels are brighter and
  // the rest equal, too few for a 9-arc.
  cv::Mat edge(21, 21, CV_8UC1, cv::Scalar(50));
  edge(cv::Rect(10, 0, 11, 21)).setTo(150);
  EXPECT_EQ(fast_score(edge, 9, 10), 0);
  // The tip of a bright square: 11 contiguous circle pixels are 100 darker.
  cv::Mat square(21, 21, CV_8UC1, cv::Scalar(50));
  square(cv::Rect(10, 10, 11, 11)).setTo(150);
  EXPECT_EQ(fast_score(square, 10, 10), 100);

  // The dot is the only corner (pixels with the dot on their circle see 1 brighter pixel).
  std::vector<FastCorner> corners;
  FastWorkspace workspace;
  detect_fast_corners(image, cv::Rect(3, 3, 15, 15), 20, &corners, &workspace);
  ASSERT_EQ(corners.size(), 1u);
  EXPECT_EQ(corners[0].x, 10);
  EXPECT_EQ(corners[0].y, 10);
  EXPECT_EQ(corners[0].response, 199.0f);  // the largest threshold at which it is a corner
}

TEST(FastCorners, RejectsRegionsOutsideTheImageAndBadThresholds) {
  const cv::Mat image(40, 40, CV_8UC1, cv::Scalar(0));
  std::vector<FastCorner> corners;
  FastWorkspace workspace;
  EXPECT_THROW(detect_fast_corners(image, cv::Rect(2, 3, 10, 10), 20, &corners, &workspace), Error);
  EXPECT_THROW(detect_fast_corners(image, cv::Rect(3, 3, 35, 10), 20, &corners, &workspace), Error);
  EXPECT_THROW(detect_fast_corners(image, cv::Rect(3, 3, 10, 10), 0, &corners, &workspace), Error);
  EXPECT_THROW(detect_fast_corners(image, cv::Rect(3, 3, 10, 10), 255, &corners, &workspace), Error);
  EXPECT_THROW(fast_score(image, 2, 10), Error);
  EXPECT_NO_THROW(detect_fast_corners(image, cv::Rect(3, 3, 34, 34), 20, &corners, &workspace));
  EXPECT_TRUE(corners.empty());
}

}  // namespace
}  // namespace geoflow
