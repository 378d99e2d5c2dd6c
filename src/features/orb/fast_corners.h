// FAST-9 corners for the ORB extractor: the 16-pixel circle of radius 3, OpenCV's corner score and
// 3x3 non-maximum suppression, scored 16 pixels at a time.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace geoflow {

struct FastCorner {
  int x = 0, y = 0;       // image pixels
  float response = 0.0f;  // OpenCV's FAST response: the largest threshold at which it is a corner
};

// Buffers a caller may keep between calls on one thread (the ORB extractor runs FAST once per
// level and once per retried cell).
struct FastWorkspace {
  std::vector<uint8_t> scores;           // three rows of scores, one pixel of zeros each side
  std::vector<int> candidates[3];        // per score row: columns that are corners
};

// Corners inside `region` of `image` (CV_8UC1) at `threshold` (1..254), non-maximum suppressed
// among the region's pixels (a pixel outside the region counts as no corner). The region must
// lie 3 pixels inside the image. Same corners, order (row by row, left to right) and responses
// as cv::FAST(image(region grown by 3 pixels), corners, threshold, true).
//
// Written by hand because cv::FAST scores its candidates one at a time: at the low threshold of
// the extractor's retry in cells without corners nearly every pixel of a real image is a
// candidate and it runs 3x slower (EuRoC 752x480: 0.27 ms at 20, 0.82 ms at 7). Here every
// pixel's score is computed with saturated differences and min/max chains over the circle, 16
// pixels per OpenCV universal-intrinsic operation, so the cost does not depend on the threshold.
void detect_fast_corners(const cv::Mat& image, const cv::Rect& region, int threshold,
                         std::vector<FastCorner>* corners, FastWorkspace* workspace);

// The FAST score of one pixel (3 pixels inside the image): over the 9-arcs of the circle whose
// pixels are all brighter (or all darker) than the centre, the largest smallest difference to
// the centre; 0 where there is no such arc. The pixel is a corner at threshold t when its score
// is above t, so OpenCV's response is the score minus one.
int fast_score(const cv::Mat& image, int x, int y);

}  // namespace geoflow
