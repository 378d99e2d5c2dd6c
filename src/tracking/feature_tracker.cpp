#include "tracking/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <string>

#include "common/error.h"
#include "features/valid_mask.h"

namespace geoflow {
namespace {

cv::Point2f to_cv(const Eigen::Vector2f& p) { return cv::Point2f(p.x(), p.y()); }

cv::Point rounded(const Eigen::Vector2f& p) {
  return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

bool mask_at(const cv::Mat& mask, const Eigen::Vector2f& uv) {
  if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) return false;
  const cv::Point p = rounded(uv);
  if (p.x < 0 || p.y < 0 || p.x >= mask.cols || p.y >= mask.rows) return false;
  return mask.at<uint8_t>(p.y, p.x) != 0;
}

}  // namespace

FeatureTracker::FeatureTracker(const CameraModel& model, const TrackingOptions& options)
    : model_(model), options_(options), valid_mask_(make_valid_mask(model, options.border_px)) {
  validate_tracking_options(options_);
}

void FeatureTracker::add_image(const cv::Mat& gray) {
  if (gray.empty() || gray.type() != CV_8UC1 || gray.cols != model_.width() ||
      gray.rows != model_.height()) {
    throw Error("feature tracker: expected an 8-bit gray image of " +
                std::to_string(model_.width()) + "x" + std::to_string(model_.height()) + ", got " +
                std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + " with " +
                std::to_string(gray.channels()) + " channel(s)");
  }
  previous_ = std::move(current_);
  current_ = ImagePyramid();
  current_.image = gray;
  const cv::Size window(options_.klt_window, options_.klt_window);
  cv::buildOpticalFlowPyramid(gray, current_.levels, window, options_.klt_levels,
                              /*withDerivatives=*/true);
}

bool FeatureTracker::is_valid(const Eigen::Vector2f& uv) const { return mask_at(valid_mask_, uv); }

void FeatureTracker::flow(const ImagePyramid& a, const ImagePyramid& b,
                          const std::vector<cv::Point2f>& p0, std::vector<cv::Point2f>* p1,
                          std::vector<uint8_t>* status, int levels) const {
  status->clear();
  if (p0.empty()) return;
  const cv::Size window(options_.klt_window, options_.klt_window);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  options_.klt_max_iterations, options_.klt_epsilon);
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(a.levels, b.levels, p0, *p1, *status, error, window, levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW, options_.klt_min_eigen);
}

void FeatureTracker::track(const std::vector<Eigen::Vector2f>& from,
                           const std::vector<Eigen::Vector2f>& initial,
                           std::vector<Eigen::Vector2f>* to, std::vector<uint8_t>* ok,
                           const std::vector<uint8_t>& predicted) const {
  const std::size_t n = from.size();
  if ((!initial.empty() && initial.size() != n) || (!predicted.empty() && predicted.size() != n)) {
    throw Error("feature tracker: " + std::to_string(initial.size()) + " initial guesses and " +
                std::to_string(predicted.size()) + " prediction flags for " + std::to_string(n) +
                " points");
  }
  to->assign(n, Eigen::Vector2f::Zero());
  ok->assign(n, 0);
  if (n == 0 || previous_.empty() || current_.empty()) return;
  const int full = options_.klt_levels;
  const int few = std::min(options_.klt_predicted_levels, full);

  // Forward: predicted tracks on few levels (retried on all where that fails), the rest on all.
  std::vector<cv::Point2f> result(n);
  std::vector<uint8_t> forward_ok(n, 0);
  std::vector<int> groups[2];  // 0: few levels, 1: all levels
  for (std::size_t i = 0; i < n; ++i) {
    result[i] = initial.empty() ? to_cv(from[i]) : to_cv(initial[i]);
    groups[!predicted.empty() && predicted[i] && few < full ? 0 : 1].push_back(static_cast<int>(i));
  }
  for (int pass = 0; pass < 2; ++pass) {
    const int levels = pass == 0 ? few : full;
    std::vector<cv::Point2f> p0, p1;
    for (int i : groups[pass]) {
      p0.push_back(to_cv(from[i]));
      p1.push_back(result[i]);
    }
    std::vector<uint8_t> status;
    flow(previous_, current_, p0, &p1, &status, levels);
    for (std::size_t j = 0; j < groups[pass].size(); ++j) {
      const int i = groups[pass][j];
      if (status[j] && is_valid(Eigen::Vector2f(p1[j].x, p1[j].y))) {
        result[i] = p1[j];
        forward_ok[i] = 1;
      } else if (pass == 0) {
        groups[1].push_back(i);  // retry from the same guess with every level
      }
    }
  }

  // Backward flow of the survivors, starting from where they came from.
  std::vector<int> alive;
  std::vector<cv::Point2f> q1, q0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!forward_ok[i]) continue;
    alive.push_back(static_cast<int>(i));
    q1.push_back(result[i]);
    q0.push_back(to_cv(from[i]));
  }
  std::vector<uint8_t> back_status;
  flow(current_, previous_, q1, &q0, &back_status, std::min(options_.klt_backward_levels, full));
  const float fb2 =
      static_cast<float>(options_.klt_forward_backward_px * options_.klt_forward_backward_px);
  for (std::size_t a = 0; a < alive.size(); ++a) {
    const int i = alive[a];
    const cv::Point2f d = q0[a] - to_cv(from[i]);
    (*to)[i] = Eigen::Vector2f(result[i].x, result[i].y);
    (*ok)[i] = back_status[a] && d.x * d.x + d.y * d.y <= fb2 ? 1 : 0;
  }
}

cv::Mat FeatureTracker::detection_mask(const std::vector<Eigen::Vector2f>& occupied) const {
  cv::Mat mask = valid_mask_.clone();
  const int radius = static_cast<int>(std::ceil(options_.min_track_distance_px));
  if (radius <= 0) return mask;
  for (const Eigen::Vector2f& uv : occupied) {
    if (std::isfinite(uv.x()) && std::isfinite(uv.y())) {
      cv::circle(mask, rounded(uv), radius, cv::Scalar(0), cv::FILLED);
    }
  }
  return mask;
}

void FeatureTracker::detect(const FeatureFrontend& frontend,
                            const std::vector<Eigen::Vector2f>& occupied, FeatureSet* out) const {
  if (current_.empty()) throw Error("feature tracker: detect() before add_image()");
  frontend.extract(current_.image, detection_mask(occupied), out);
}

std::vector<int> select_spread_keypoints(const std::vector<Keypoint>& candidates,
                                         const std::vector<Eigen::Vector2f>& occupied,
                                         double min_distance_px, int max_count, int width,
                                         int height) {
  std::vector<int> chosen;
  if (max_count <= 0 || candidates.empty() || width <= 0 || height <= 0) return chosen;
  std::vector<int> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return candidates[a].response > candidates[b].response; });
  // Occupancy image: a disc around every taken position; a candidate on a free pixel is at
  // least (about) min_distance_px from all of them.
  cv::Mat taken(height, width, CV_8UC1, cv::Scalar(0));
  const int radius = static_cast<int>(std::ceil(min_distance_px));
  auto occupy = [&](const Eigen::Vector2f& uv) {
    if (radius > 0) cv::circle(taken, rounded(uv), radius, cv::Scalar(255), cv::FILLED);
  };
  for (const Eigen::Vector2f& uv : occupied) {
    if (std::isfinite(uv.x()) && std::isfinite(uv.y())) occupy(uv);
  }
  for (int i : order) {
    const Eigen::Vector2f& uv = candidates[i].uv;
    const cv::Point p = rounded(uv);
    if (p.x < 0 || p.y < 0 || p.x >= width || p.y >= height) continue;
    if (taken.at<uint8_t>(p.y, p.x) != 0) continue;
    chosen.push_back(i);
    occupy(uv);
    if (static_cast<int>(chosen.size()) >= max_count) break;
  }
  return chosen;
}

}  // namespace geoflow
