#include "features/orb/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/error.h"
#include "features/orb/fast_corners.h"
#include "features/orb/quadtree_distribution.h"

namespace geoflow {
namespace {

// Reflected border around every level, so the rotated BRIEF pairs of keypoints near the detection
// border read image-like pixels rather than a hard edge (ORB-SLAM's EDGE_THRESHOLD, 19), and
// wider than OpenCV's ORB edge filter (31 px) so that a described keypoint anywhere in the level
// keeps its descriptor. The blur and the BRIEF pairs of a detected keypoint read no pixel more
// than 19 px out, so its descriptor does not depend on the width beyond that.
constexpr int kPad = 40;

struct PyramidLevel {
  cv::Mat padded;                           // level image with kPad reflected pixels on every side
  cv::Mat image;                            // the level itself (a view into padded)
  double to_full_x = 1.0, to_full_y = 1.0;  // full width / level width (and heights)
};

// Half-widths of the integer disc u^2 + v^2 <= r^2 for v = 0..r (symmetric under x <-> y, so
// the centroid rotates with the image).
std::vector<int> disc_half_widths(int r) {
  std::vector<int> half(static_cast<std::size_t>(r) + 1);
  for (int v = 0; v <= r; ++v) {
    int u = 0;
    while ((u + 1) * (u + 1) + v * v <= r * r) ++u;
    half[static_cast<std::size_t>(v)] = u;
  }
  return half;
}

// FAST corners of one pyramid level inside [kEdge, size - kEdge) and the mask, in level pixels.
// ORB-SLAM's two thresholds: FAST at fast_threshold over the whole detection area, then at
// min_fast_threshold inside each cell that got no corner, so low-contrast regions still get
// some. (One high-threshold pass over the level, rather than one per cell, avoids
// non-maximum-suppression seams at cell borders and per-call overhead.)
template <typename InsideMask>
std::vector<DistributionCandidate> detect_corners(const cv::Mat& image, const OrbOptions& options,
                                                  const InsideMask& inside_mask) {
  constexpr int kEdge = OrbExtractor::kEdge;
  const int rw = image.cols - 2 * kEdge, rh = image.rows - 2 * kEdge;
  const int cols =
      std::max(1, static_cast<int>(std::lround(static_cast<double>(rw) / options.cell_size)));
  const int rows =
      std::max(1, static_cast<int>(std::lround(static_cast<double>(rh) / options.cell_size)));
  // Integer cell bounds: cell i spans [x_bound[i], x_bound[i + 1]) in level pixels.
  std::vector<int> x_bound(static_cast<std::size_t>(cols) + 1),
      y_bound(static_cast<std::size_t>(rows) + 1);
  for (int i = 0; i <= cols; ++i) x_bound[static_cast<std::size_t>(i)] = kEdge + i * rw / cols;
  for (int j = 0; j <= rows; ++j) y_bound[static_cast<std::size_t>(j)] = kEdge + j * rh / rows;
  std::vector<int> col_of(static_cast<std::size_t>(rw)), row_of(static_cast<std::size_t>(rh));
  for (int i = 0; i < cols; ++i) {
    for (int x = x_bound[static_cast<std::size_t>(i)]; x < x_bound[static_cast<std::size_t>(i) + 1];
         ++x) {
      col_of[static_cast<std::size_t>(x - kEdge)] = i;
    }
  }
  for (int j = 0; j < rows; ++j) {
    for (int y = y_bound[static_cast<std::size_t>(j)]; y < y_bound[static_cast<std::size_t>(j) + 1];
         ++y) {
      row_of[static_cast<std::size_t>(y - kEdge)] = j;
    }
  }

  std::vector<DistributionCandidate> chosen;
  std::vector<bool> cell_has_corner(static_cast<std::size_t>(cols * rows), false);
  // FAST on `region` (level pixels) at `threshold`; keeps the corners inside the mask and
  // marks their cells.
  std::vector<FastCorner> fast;
  FastWorkspace workspace;
  auto detect = [&](const cv::Rect& region, int threshold) {
    detect_fast_corners(image, region, threshold, &fast, &workspace);
    for (const FastCorner& corner : fast) {
      const float x = static_cast<float>(corner.x), y = static_cast<float>(corner.y);
      if (!inside_mask(x, y)) continue;
      cell_has_corner[static_cast<std::size_t>(row_of[static_cast<std::size_t>(corner.y - kEdge)] * cols +
                                               col_of[static_cast<std::size_t>(corner.x - kEdge)])] = true;
      chosen.push_back({x, y, corner.response});
    }
  };
  detect(cv::Rect(kEdge, kEdge, rw, rh), options.fast_threshold);
  if (options.min_fast_threshold < options.fast_threshold) {
    for (int j = 0; j < rows; ++j) {
      for (int i = 0; i < cols; ++i) {
        if (cell_has_corner[static_cast<std::size_t>(j * cols + i)]) continue;
        const int x0 = x_bound[static_cast<std::size_t>(i)],
                  y0 = y_bound[static_cast<std::size_t>(j)];
        const cv::Rect cell(x0, y0, x_bound[static_cast<std::size_t>(i) + 1] - x0,
                            y_bound[static_cast<std::size_t>(j) + 1] - y0);
        if (cell.width > 0 && cell.height > 0) detect(cell, options.min_fast_threshold);
      }
    }
  }

  return chosen;
}

}  // namespace

float intensity_centroid_angle(const cv::Mat& image, int x, int y) {
  static const std::vector<int> half = disc_half_widths(OrbExtractor::kHalfPatch);
  const int r = OrbExtractor::kHalfPatch;
  long m01 = 0, m10 = 0;
  for (int v = -r; v <= r; ++v) {
    const uint8_t* row = image.ptr<uint8_t>(y + v);
    const int hw = half[static_cast<std::size_t>(std::abs(v))];
    for (int u = -hw; u <= hw; ++u) {
      const int value = row[x + u];
      m10 += static_cast<long>(u) * value;
      m01 += static_cast<long>(v) * value;
    }
  }
  float angle = static_cast<float>(std::atan2(static_cast<double>(m01), static_cast<double>(m10)) *
                                   180.0 / CV_PI);
  if (angle < 0.0f) angle += 360.0f;
  if (angle >= 360.0f) angle -= 360.0f;
  return angle;
}

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  const OrbOptions& o = options_;
  if (o.max_keypoints < 1) throw Error("ORB: max_keypoints must be >= 1");
  if (!(o.scale_factor > 1.0f) || !std::isfinite(o.scale_factor) || o.scale_factor > 4.0f) {
    throw Error("ORB: scale_factor must be in (1, 4], got " + std::to_string(o.scale_factor));
  }
  if (o.levels < 1 || o.levels > 32) throw Error("ORB: levels must be in [1, 32]");
  if (o.min_fast_threshold < 1 || o.fast_threshold < o.min_fast_threshold ||
      o.fast_threshold > 254) {
    throw Error("ORB: need 1 <= min_fast_threshold <= fast_threshold <= 254");
  }
  if (o.cell_size < 8) throw Error("ORB: cell_size must be >= 8 pixels");

  level_scales_.resize(static_cast<std::size_t>(o.levels));
  for (int l = 0; l < o.levels; ++l) {
    level_scales_[static_cast<std::size_t>(l)] = static_cast<float>(std::pow(o.scale_factor, l));
  }
  // n_l = n_0 q^l with q = 1/s and sum n_l = N; the last level takes the rounding remainder.
  const double q = 1.0 / o.scale_factor;
  const double n0 = o.max_keypoints * (1.0 - q) / (1.0 - std::pow(q, o.levels));
  level_budgets_.assign(static_cast<std::size_t>(o.levels), 0);
  int assigned = 0;
  for (int l = 0; l + 1 < o.levels; ++l) {
    const int n =
        std::min(o.max_keypoints - assigned, static_cast<int>(std::lround(n0 * std::pow(q, l))));
    level_budgets_[static_cast<std::size_t>(l)] = n;
    assigned += n;
  }
  level_budgets_.back() = std::max(0, o.max_keypoints - assigned);
}

void OrbExtractor::extract(const cv::Mat& gray, const cv::Mat& mask,
                           std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const {
  if (keypoints == nullptr || descriptors == nullptr) throw Error("ORB: null output");
  run(gray, mask, keypoints, descriptors, nullptr, nullptr);
}

void OrbExtractor::describe(const cv::Mat& gray, std::vector<Keypoint>* keypoints, cv::Mat* descriptors) const {
  if (keypoints == nullptr || descriptors == nullptr) throw Error("ORB describe: null output");
  run(gray, cv::Mat(), nullptr, nullptr, keypoints, descriptors);
}

void OrbExtractor::extract_and_describe(const cv::Mat& gray, const cv::Mat& mask, std::vector<Keypoint>* keypoints,
                                        cv::Mat* descriptors, std::vector<Keypoint>* given,
                                        cv::Mat* given_descriptors) const {
  if (keypoints == nullptr || descriptors == nullptr || given == nullptr || given_descriptors == nullptr) {
    throw Error("ORB: null output");
  }
  run(gray, mask, keypoints, descriptors, given, given_descriptors);
}

void OrbExtractor::run(const cv::Mat& gray, const cv::Mat& mask, std::vector<Keypoint>* keypoints,
                       cv::Mat* descriptors, std::vector<Keypoint>* given, cv::Mat* given_descriptors) const {
  if (gray.empty() || gray.type() != CV_8UC1) throw Error("ORB: expected a CV_8UC1 image");
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size())) {
    throw Error("ORB: the mask must be CV_8UC1 and of the image's size");
  }
  const bool detect = keypoints != nullptr;
  if (detect) keypoints->clear();
  if (given != nullptr) given_descriptors->create(static_cast<int>(given->size()), 32, CV_8U);
  const int full_w = gray.cols, full_h = gray.rows;

  // Levels to build: all of them for detection, else up to the highest given octave.
  int top_level = detect ? options_.levels - 1 : -1;
  if (given != nullptr) {
    for (const Keypoint& kp : *given) top_level = std::max(top_level, std::min(kp.octave, options_.levels - 1));
  }

  // Pyramid, each level resized from the previous one (as ORB-SLAM), with a reflected border.
  std::vector<PyramidLevel> pyramid;
  for (int l = 0; l <= top_level; ++l) {
    const float s = level_scales_[static_cast<std::size_t>(l)];
    const cv::Size size(static_cast<int>(std::lround(full_w / s)),
                        static_cast<int>(std::lround(full_h / s)));
    if (size.width <= 2 * kEdge || size.height <= 2 * kEdge) break;
    PyramidLevel level;
    // The level is written into the middle of its padded image and the border filled around it
    // in place (copyMakeBorder skips the copy of rows that already are where they belong).
    level.padded.create(size.height + 2 * kPad, size.width + 2 * kPad, CV_8UC1);
    level.image = level.padded(cv::Rect(kPad, kPad, size.width, size.height));
    if (l == 0) {
      gray.copyTo(level.image);
    } else {
      cv::resize(pyramid.back().image, level.image, size, 0.0, 0.0, cv::INTER_LINEAR);
    }
    // ISOLATED: the level is a view of padded; its surroundings there are not image pixels.
    cv::copyMakeBorder(level.image, level.padded, kPad, kPad, kPad, kPad,
                       cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED);
    // cv::resize maps pixel centres: full = (level + 0.5) * full_size / level_size - 0.5,
    // and chaining such maps multiplies the ratios.
    level.to_full_x = static_cast<double>(full_w) / size.width;
    level.to_full_y = static_cast<double>(full_h) / size.height;
    pyramid.push_back(std::move(level));
  }

  // Given keypoints by level (octave clamped to the pyramid), each with its orientation there.
  std::vector<std::vector<int>> given_by_level(pyramid.size());
  if (given != nullptr && !pyramid.empty()) {
    for (std::size_t i = 0; i < given->size(); ++i) {
      Keypoint& kp = (*given)[i];
      const int level = std::clamp(kp.octave, 0, static_cast<int>(pyramid.size()) - 1);
      kp.octave = level;
      kp.scale = level_scales_[static_cast<std::size_t>(level)];
      given_by_level[static_cast<std::size_t>(level)].push_back(static_cast<int>(i));
    }
  }

  std::vector<cv::Mat> level_descriptors;
  int carry = 0;
  for (std::size_t l = 0; l < pyramid.size(); ++l) {
    const PyramidLevel& level = pyramid[l];
    // Given keypoints: the inverse of the level -> full map (pixel centres), rounded to the
    // pixel grid detected corners lie on; class_id -1 - index tells them from detected ones.
    std::vector<cv::KeyPoint> given_keypoints;
    const double to_level_x = static_cast<double>(level.image.cols) / full_w;
    const double to_level_y = static_cast<double>(level.image.rows) / full_h;
    for (int index : given_by_level[l]) {
      Keypoint& kp = (*given)[static_cast<std::size_t>(index)];
      const int x = std::clamp(static_cast<int>(std::lround((kp.uv.x() + 0.5) * to_level_x - 0.5)), 0,
                               level.image.cols - 1);
      const int y = std::clamp(static_cast<int>(std::lround((kp.uv.y() + 0.5) * to_level_y - 0.5)), 0,
                               level.image.rows - 1);
      kp.angle = intensity_centroid_angle(level.padded, x + kPad, y + kPad);
      given_keypoints.emplace_back(cv::Point2f(static_cast<float>(x + kPad), static_cast<float>(y + kPad)), 31.0f,
                                   kp.angle, kp.response, 0, -1 - index);
    }
    if (!detect) {
      if (!given_keypoints.empty()) describe_level(level.padded, given_keypoints, {}, nullptr, given_descriptors);
      continue;
    }
    const int target = level_budgets_[l] + (options_.carry_unused_budget ? carry : 0);
    const int w = level.image.cols, h = level.image.rows;
    const int rw = w - 2 * kEdge, rh = h - 2 * kEdge;
    auto to_full = [&](float x, float y) {
      return Eigen::Vector2f(static_cast<float>((x + 0.5) * level.to_full_x - 0.5),
                             static_cast<float>((y + 0.5) * level.to_full_y - 0.5));
    };
    auto inside_mask = [&](float x, float y) {
      if (mask.empty()) return true;
      const Eigen::Vector2f uv = to_full(x, y);
      const int u = std::clamp(static_cast<int>(std::lround(uv.x())), 0, full_w - 1);
      const int v = std::clamp(static_cast<int>(std::lround(uv.y())), 0, full_h - 1);
      return mask.at<uint8_t>(v, u) != 0;
    };

    const std::vector<DistributionCandidate> chosen =
        detect_corners(level.image, options_, inside_mask);
    const std::vector<int> kept =
        distribute_quadtree(chosen,
                            cv::Rect2f(static_cast<float>(kEdge), static_cast<float>(kEdge),
                                       static_cast<float>(rw), static_cast<float>(rh)),
                            target);
    carry = std::max(0, target - static_cast<int>(kept.size()));
    if (kept.empty()) {
      if (!given_keypoints.empty()) describe_level(level.padded, given_keypoints, {}, nullptr, given_descriptors);
      continue;
    }

    // Orientation here, rotated BRIEF in describe_level (with the given keypoints).
    std::vector<cv::KeyPoint> cv_keypoints;
    cv_keypoints.reserve(kept.size());
    for (int i : kept) {
      const DistributionCandidate& c = chosen[static_cast<std::size_t>(i)];
      const float angle =
          intensity_centroid_angle(level.image, static_cast<int>(c.x), static_cast<int>(c.y));
      cv_keypoints.emplace_back(cv::Point2f(c.x + kPad, c.y + kPad), 31.0f, angle, c.response, 0,
                                static_cast<int>(cv_keypoints.size()));
    }
    const std::vector<cv::KeyPoint> requested = cv_keypoints;
    cv::Mat desc;
    std::vector<int> order;  // detected keypoints (class ids) in the order of desc's rows
    describe_level(level.padded, given_keypoints, cv_keypoints, &order, given_descriptors, &desc);
    const float s = level_scales_[l];
    for (int k = 0; k < desc.rows; ++k) {
      const cv::KeyPoint& asked = requested.at(static_cast<std::size_t>(order[static_cast<std::size_t>(k)]));
      Keypoint kp;
      kp.uv = to_full(asked.pt.x - kPad, asked.pt.y - kPad);
      kp.octave = static_cast<int>(l);
      kp.scale = s;
      kp.angle = asked.angle;
      kp.response = asked.response;
      keypoints->push_back(kp);
    }
    level_descriptors.push_back(desc);
    if (options_.carry_unused_budget) {
      carry += static_cast<int>(kept.size()) - desc.rows;  // a dropped keypoint frees its slot
    }
  }
  if (!detect) return;
  if (level_descriptors.empty()) {
    descriptors->create(0, 32, CV_8U);
  } else {
    cv::vconcat(level_descriptors, *descriptors);
  }
}

void OrbExtractor::describe_level(const cv::Mat& padded, const std::vector<cv::KeyPoint>& given,
                                  const std::vector<cv::KeyPoint>& detected, std::vector<int>* detected_order,
                                  cv::Mat* given_descriptors, cv::Mat* detected_descriptors) const {
  // Rotated BRIEF via OpenCV on this level alone (one-level ORB, keypoints in the padded image,
  // so they are far inside its edge filter and none is dropped): the same blur, pattern and
  // rotation as OpenCV's and ORB-SLAM's ORB, so vocabularies trained on either stay usable. One
  // call for the detected and the given keypoints: the level is blurred once. class_id carries
  // our indices through in case OpenCV reorders or drops any.
  std::vector<cv::KeyPoint> all = detected;
  all.insert(all.end(), given.begin(), given.end());
  if (all.empty()) return;
  cv::Mat desc;
  cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(all.size()), 1.2f, 1, 31, 0, 2, cv::ORB::HARRIS_SCORE,
                                         31, options_.fast_threshold);
  orb->compute(padded, all, desc);
  if (desc.rows != static_cast<int>(all.size()) || desc.cols != 32) {
    throw Error("ORB: OpenCV dropped keypoints or returned descriptors of an unexpected shape");
  }
  std::vector<int> detected_rows;
  for (int k = 0; k < desc.rows; ++k) {
    const int id = all[static_cast<std::size_t>(k)].class_id;
    if (id < 0) {
      desc.row(k).copyTo(given_descriptors->row(-1 - id));
    } else {
      detected_rows.push_back(k);
      if (detected_order != nullptr) detected_order->push_back(id);
    }
  }
  if (detected_descriptors != nullptr) {
    detected_descriptors->create(static_cast<int>(detected_rows.size()), 32, CV_8U);
    for (std::size_t r = 0; r < detected_rows.size(); ++r) {
      desc.row(detected_rows[r]).copyTo(detected_descriptors->row(static_cast<int>(r)));
    }
  }
}

}  // namespace geoflow
