#include "features/valid_mask.h"

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/error.h"

namespace geoflow {

cv::Mat make_valid_mask(const CameraModel& model, int border) {
  if (border < 0)
    throw Error("make_valid_mask: border must be >= 0, got " + std::to_string(border));
  const int w = model.width(), h = model.height();
  if (w <= 0 || h <= 0) throw Error("make_valid_mask: the camera model has an empty image");
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < h; ++v) {
    uint8_t* row = mask.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d bearing;
      Eigen::Vector2d back;
      // The round trip guards against iterative undistortion that "succeeds" far from the truth.
      if (model.unproject(uv, &bearing) && model.project(bearing, &back) &&
          (back - uv).squaredNorm() < 0.25) {
        row[u] = 255;
      }
    }
  }
  if (border > 0) {
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * border + 1, 2 * border + 1));
    // Constant-zero outside the image, so the image edges also get the margin.
    cv::erode(mask, mask, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  }
  return mask;
}

}  // namespace geoflow
