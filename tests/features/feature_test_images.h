// Images for the features tests: seeded synthetic textures drawn with OpenCV, and the optional
// real graf1/graf3 pair (Debian package opencv-doc) with its ground-truth homography.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

namespace geoflow {
namespace test {

// One (dx, dy) offset, dy drawn first (see make_textured_image).
inline cv::Point2d draw_offset(std::uniform_real_distribution<double>& d, std::mt19937_64& rng) {
  const double dy = d(rng);
  const double dx = d(rng);
  return {dx, dy};
}

// Random filled circles, rectangles, triangles and lines of random grey levels, spread uniformly
// over a grey background, lightly blurred so edges span a pixel or two like a real lens.
inline cv::Mat make_textured_image(int width, int height, uint64_t seed, int shapes = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255), kind(0, 3);
  std::uniform_real_distribution<double> x(0.0, width), y(0.0, height);
  std::uniform_real_distribution<double> size(4.0, 28.0);
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(128));
  if (shapes <= 0) shapes = width * height / 300;
  for (int i = 0; i < shapes; ++i) {
    // Draws in statements of their own: the order of a call's arguments is unspecified (gcc
    // evaluates them right to left, clang left to right), and every compiler must see one image.
    // The order is gcc's, so the images the tests were tuned on stay the same.
    const double cy = y(rng);
    const double cx = x(rng);
    const cv::Point2d c(cx, cy);
    const double s = size(rng);
    const cv::Scalar colour(grey(rng));
    switch (kind(rng)) {
      case 0:
        cv::circle(image, c, static_cast<int>(s * 0.6), colour, cv::FILLED, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(image,
                      cv::Rect(static_cast<int>(c.x), static_cast<int>(c.y), static_cast<int>(s),
                               static_cast<int>(s * 0.7)),
                      colour, cv::FILLED, cv::LINE_AA);
        break;
      case 2: {
        std::uniform_real_distribution<double> d(-s, s);
        const cv::Point2d p1 = draw_offset(d, rng), p2 = draw_offset(d, rng);
        const cv::Point pts[3] = {cv::Point(c), cv::Point(c + p1), cv::Point(c + p2)};
        cv::fillConvexPoly(image, pts, 3, colour, cv::LINE_AA);
        break;
      }
      default: {
        std::uniform_real_distribution<double> d(-2 * s, 2 * s);
        cv::line(image, c, c + draw_offset(d, rng), colour, 2, cv::LINE_AA);
        break;
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  return image;
}

inline std::string opencv_doc_data(const std::string& name) {
  return "/usr/share/doc/opencv-doc/examples/data/" + name;
}

// graf1 and graf3 in grey and the homography H13 (graf1 pixels -> graf3 pixels); false when the
// files are not installed.
inline bool load_graf_pair(cv::Mat* graf1, cv::Mat* graf3, cv::Matx33d* H13) {
  *graf1 = cv::imread(opencv_doc_data("graf1.png"), cv::IMREAD_GRAYSCALE);
  *graf3 = cv::imread(opencv_doc_data("graf3.png"), cv::IMREAD_GRAYSCALE);
  if (graf1->empty() || graf3->empty()) return false;
  cv::FileStorage fs(opencv_doc_data("H1to3p.xml"), cv::FileStorage::READ);
  if (!fs.isOpened()) return false;
  cv::Mat H;
  fs["H13"] >> H;
  if (H.rows != 3 || H.cols != 3) return false;
  H.convertTo(H, CV_64F);
  *H13 = cv::Matx33d(H);
  return true;
}

inline cv::Point2d apply_homography(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

}  // namespace test
}  // namespace geoflow
