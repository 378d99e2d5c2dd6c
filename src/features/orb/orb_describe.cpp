// OrbFrontend::describe: orientation and rotated BRIEF for keypoints the extractor did not
// detect (optical-flow tracks), on the same pyramid as OrbExtractor::extract.
#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

// Reflected border around every level: wider than OpenCV's ORB edge filter (31 px) so a
// keypoint anywhere in the level image keeps its descriptor, and than the orientation disc.
constexpr int kDescribePad = 40;

}  // namespace

void OrbFrontend::describe(const cv::Mat& gray, std::vector<Keypoint>* keypoints,
                           cv::Mat* descriptors) const {
  if (keypoints == nullptr || descriptors == nullptr) throw Error("ORB describe: null output");
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw Error("ORB describe: expected a non-empty CV_8UC1 image");
  }
  descriptors->create(static_cast<int>(keypoints->size()), 32, CV_8U);
  if (keypoints->empty()) return;

  // The extractor's pyramid: each level resized from the previous one, same sizes.
  const std::vector<float>& scales = extractor_.level_scales();
  int max_octave = 0;
  for (const Keypoint& kp : *keypoints) max_octave = std::max(max_octave, kp.octave);
  std::vector<cv::Mat> levels;
  for (std::size_t l = 0; l < scales.size() && static_cast<int>(l) <= max_octave; ++l) {
    const cv::Size size(static_cast<int>(std::lround(gray.cols / scales[l])),
                        static_cast<int>(std::lround(gray.rows / scales[l])));
    if (size.width <= 2 * OrbExtractor::kEdge || size.height <= 2 * OrbExtractor::kEdge) break;
    cv::Mat level;
    if (l == 0) {
      level = gray;
    } else {
      cv::resize(levels.back(), level, size, 0.0, 0.0, cv::INTER_LINEAR);
    }
    levels.push_back(level);
  }

  std::vector<std::vector<int>> by_level(levels.size());
  for (std::size_t i = 0; i < keypoints->size(); ++i) {
    Keypoint& kp = (*keypoints)[i];
    const int level = std::clamp(kp.octave, 0, static_cast<int>(levels.size()) - 1);
    kp.octave = level;
    kp.scale = scales[static_cast<std::size_t>(level)];
    by_level[static_cast<std::size_t>(level)].push_back(static_cast<int>(i));
  }

  for (std::size_t l = 0; l < levels.size(); ++l) {
    if (by_level[l].empty()) continue;
    const cv::Mat& image = levels[l];
    cv::Mat padded;
    cv::copyMakeBorder(image, padded, kDescribePad, kDescribePad, kDescribePad, kDescribePad,
                       cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED);
    const double to_level_x = static_cast<double>(image.cols) / gray.cols;
    const double to_level_y = static_cast<double>(image.rows) / gray.rows;
    std::vector<cv::KeyPoint> cv_keypoints;
    for (int index : by_level[l]) {
      Keypoint& kp = (*keypoints)[static_cast<std::size_t>(index)];
      // Inverse of the extractor's level -> full map (pixel centres), rounded to the pixel
      // grid the extractor's corners lie on.
      const int x = std::clamp(static_cast<int>(std::lround((kp.uv.x() + 0.5) * to_level_x - 0.5)),
                               0, image.cols - 1);
      const int y = std::clamp(static_cast<int>(std::lround((kp.uv.y() + 0.5) * to_level_y - 0.5)),
                               0, image.rows - 1);
      kp.angle = intensity_centroid_angle(padded, x + kDescribePad, y + kDescribePad);
      cv_keypoints.emplace_back(cv::Point2f(static_cast<float>(x + kDescribePad),
                                            static_cast<float>(y + kDescribePad)),
                                31.0f, kp.angle, kp.response, 0, index);
    }
    cv::Mat desc;
    cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(cv_keypoints.size()), 1.2f, 1, 31, 0,
                                           2, cv::ORB::HARRIS_SCORE, 31,
                                           extractor_.options().fast_threshold);
    orb->compute(padded, cv_keypoints, desc);
    if (desc.rows != static_cast<int>(by_level[l].size()) || desc.cols != 32) {
      throw Error("ORB describe: OpenCV dropped keypoints or returned an unexpected shape");
    }
    for (int k = 0; k < desc.rows; ++k) {
      desc.row(k).copyTo(descriptors->row(cv_keypoints[static_cast<std::size_t>(k)].class_id));
    }
  }
}

}  // namespace geoflow
