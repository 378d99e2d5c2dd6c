#include "mapping/rotated_view.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace geoflow {

RotatedView::RotatedView(const CameraModel& model_i, const CameraModel& model_j, const Eigen::Matrix3d& R_ci_cj)
    : model_i_(model_i), R_ci_cj_(R_ci_cj), width_j_(model_j.width()), height_j_(model_j.height()) {
  map_x_.create(model_i.height(), model_i.width(), CV_32F);
  map_y_.create(model_i.height(), model_i.width(), CV_32F);
  const Eigen::Matrix3d R_cj_ci = R_ci_cj.transpose();
  for (int v = 0; v < model_i.height(); ++v) {
    for (int u = 0; u < model_i.width(); ++u) {
      Eigen::Vector3d bearing_i;
      Eigen::Vector2d uv_j(-1.0, -1.0);  // outside: remap repeats the border
      if (!model_i.unproject(Eigen::Vector2d(u, v), &bearing_i) || !model_j.project(R_cj_ci * bearing_i, &uv_j)) {
        uv_j = Eigen::Vector2d(-1.0, -1.0);
      }
      map_x_.at<float>(v, u) = static_cast<float>(uv_j.x());
      map_y_.at<float>(v, u) = static_cast<float>(uv_j.y());
    }
  }
}

cv::Mat RotatedView::warp(const cv::Mat& image_j) const {
  if (image_j.empty() || image_j.type() != CV_8UC1 || image_j.cols != width_j_ || image_j.rows != height_j_) {
    throw Error("RotatedView::warp: expected a CV_8UC1 image of camera j's size");
  }
  cv::Mat out;
  cv::remap(image_j, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

cv::Mat RotatedView::describe(const FeatureFrontend& frontend, const cv::Mat& image_j,
                              const std::vector<Keypoint>& keypoints_j,
                              const std::vector<Eigen::Vector3d>& bearings_j, std::vector<bool>* valid) const {
  if (valid == nullptr || bearings_j.size() != keypoints_j.size()) {
    throw Error("RotatedView::describe: one bearing per keypoint and a valid vector are needed");
  }
  valid->assign(keypoints_j.size(), false);
  std::vector<Keypoint> moved;
  std::vector<std::size_t> index;
  for (std::size_t k = 0; k < keypoints_j.size(); ++k) {
    if (bearings_j[k].squaredNorm() == 0.0) continue;
    Eigen::Vector2d uv_i;
    if (!model_i_.project(R_ci_cj_ * bearings_j[k], &uv_i) || !model_i_.in_image(uv_i)) continue;
    Keypoint kp = keypoints_j[k];
    kp.uv = uv_i.cast<float>();
    moved.push_back(kp);
    index.push_back(k);
    (*valid)[k] = true;
  }
  const int cols = frontend.descriptor_kind() == DescriptorKind::kBinary256 ? 32 : 0;
  cv::Mat rows;
  if (!moved.empty()) frontend.describe(warp(image_j), &moved, &rows);
  cv::Mat out = cv::Mat::zeros(static_cast<int>(keypoints_j.size()), rows.empty() ? cols : rows.cols,
                               rows.empty() ? CV_8U : rows.type());
  for (std::size_t m = 0; m < index.size(); ++m) rows.row(static_cast<int>(m)).copyTo(out.row(static_cast<int>(index[m])));
  return out;
}

namespace {

// Zero-mean normalised cross-correlation of two CV_32F patches of the same size.
double zncc(const cv::Mat& a, const cv::Mat& b) {
  const cv::Scalar ma = cv::mean(a), mb = cv::mean(b);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* pb = b.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) {
      const double da = pa[x] - ma[0], db = pb[x] - mb[0];
      sab += da * db;
      saa += da * da;
      sbb += db * db;
    }
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : -1.0;
}

}  // namespace

std::optional<double> RotatedView::search_range(const cv::Mat& image_i, const cv::Mat& warped_j,
                                                const Eigen::Vector2d& uv_i, float keypoint_scale,
                                                const Eigen::Vector3d& f_i, const Eigen::Vector3d& c_j,
                                                const EpipolarSearchOptions& o) const {
  const int half = std::max(2, static_cast<int>(std::lround(o.half_patch_px * std::max(1.0f, keypoint_scale))));
  const cv::Size size(2 * half + 1, 2 * half + 1);
  if (!model_i_.in_image(uv_i, half + 1)) return std::nullopt;
  cv::Mat reference;
  cv::getRectSubPix(image_i, size, cv::Point2f(static_cast<float>(uv_i.x()), static_cast<float>(uv_i.y())), reference,
                    CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(reference, mean, stddev);
  if (stddev[0] < o.min_patch_std) return std::nullopt;

  // Samples uniform in inverse range, about half a pixel apart along the curve.
  const double rho_near = 1.0 / o.min_range_m, rho_far = 1.0 / o.max_range_m;
  auto pixel_at = [&](double rho, Eigen::Vector2d* uv) {
    return model_i_.project(f_i / rho - c_j, uv) && model_i_.in_image(*uv, half + 1);
  };
  Eigen::Vector2d a, b;
  if (!model_i_.project(f_i / rho_far - c_j, &a) || !model_i_.project(f_i / rho_near - c_j, &b)) return std::nullopt;
  const int samples = std::clamp(static_cast<int>(std::ceil(2.0 * (b - a).norm())), 2, 1000);
  std::vector<double> score(static_cast<std::size_t>(samples), -1.0);
  std::vector<Eigen::Vector2d> where(static_cast<std::size_t>(samples), Eigen::Vector2d::Zero());
  int best = -1;
  for (int s = 0; s < samples; ++s) {
    const double rho = rho_far + (rho_near - rho_far) * s / (samples - 1);
    Eigen::Vector2d uv;
    if (!pixel_at(rho, &uv)) continue;
    cv::Mat patch;
    cv::getRectSubPix(warped_j, size, cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), patch,
                      CV_32F);
    score[static_cast<std::size_t>(s)] = zncc(reference, patch);
    where[static_cast<std::size_t>(s)] = uv;
    if (best < 0 || score[static_cast<std::size_t>(s)] > score[static_cast<std::size_t>(best)]) best = s;
  }
  if (best < 0 || score[static_cast<std::size_t>(best)] < o.min_zncc) return std::nullopt;
  double second = -1.0;
  for (int s = 0; s < samples; ++s) {
    if (score[static_cast<std::size_t>(s)] > -1.0 &&
        (where[static_cast<std::size_t>(s)] - where[static_cast<std::size_t>(best)]).norm() > 3.0) {
      second = std::max(second, score[static_cast<std::size_t>(s)]);
    }
  }
  if (second > score[static_cast<std::size_t>(best)] - o.min_zncc_margin) return std::nullopt;
  // Sub-sample peak: a parabola through the best score and its neighbours.
  double offset = 0.0;
  if (best > 0 && best + 1 < samples && score[static_cast<std::size_t>(best - 1)] > -1.0 &&
      score[static_cast<std::size_t>(best + 1)] > -1.0) {
    const double l = score[static_cast<std::size_t>(best - 1)], m = score[static_cast<std::size_t>(best)],
                 r = score[static_cast<std::size_t>(best + 1)];
    const double denominator = l - 2.0 * m + r;
    if (denominator < 0.0) offset = std::clamp(0.5 * (l - r) / denominator, -0.5, 0.5);
  }
  const double rho = rho_far + (rho_near - rho_far) * (best + offset) / (samples - 1);
  return 1.0 / rho;
}

}  // namespace geoflow
