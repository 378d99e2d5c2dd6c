#include "features/orb/fast_corners.h"

#include <algorithm>
#include <array>
#include <opencv2/core/hal/intrin.hpp>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

constexpr int kCircle = 16;
constexpr int kArc = 9;     // FAST-9: 9 contiguous circle pixels on one side
constexpr int kRadius = 3;  // the circle's radius; no corner closer to the image edge
// The Bresenham circle of radius 3, clockwise from the top (FAST's order).
constexpr std::array<int, kCircle> kCircleX = {0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3, -3, -3, -2, -1};
constexpr std::array<int, kCircle> kCircleY = {-3, -3, -2, -1, 0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3};

std::array<int, kCircle> circle_offsets(std::size_t step) {
  std::array<int, kCircle> offsets{};
  for (int k = 0; k < kCircle; ++k) {
    offsets[static_cast<std::size_t>(k)] =
        kCircleY[static_cast<std::size_t>(k)] * static_cast<int>(step) + kCircleX[static_cast<std::size_t>(k)];
  }
  return offsets;
}

// Score of the pixel at p: max over the 16 arcs of 9 of the smallest brighter-by (or
// darker-by) difference on the arc, 0 where no arc is one-sided.
int score_at(const uint8_t* p, const std::array<int, kCircle>& offsets) {
  std::array<int, kCircle + kArc - 1> d{};
  const int centre = p[0];
  for (int k = 0; k < kCircle; ++k) {
    d[static_cast<std::size_t>(k)] = static_cast<int>(p[offsets[static_cast<std::size_t>(k)]]) - centre;
  }
  for (int k = kCircle; k < kCircle + kArc - 1; ++k) d[static_cast<std::size_t>(k)] = d[static_cast<std::size_t>(k - kCircle)];
  int best = 0;
  for (int k = 0; k < kCircle; ++k) {
    int lo = d[static_cast<std::size_t>(k)], hi = lo;
    for (int j = 1; j < kArc; ++j) {
      lo = std::min(lo, d[static_cast<std::size_t>(k + j)]);
      hi = std::max(hi, d[static_cast<std::size_t>(k + j)]);
    }
    best = std::max(best, std::max(lo, -hi));
  }
  return best;
}

// FAST's quick test on the 16 pixels from q on: a 9-arc holds one of circle pixels 0 and 8 and
// one of 4 and 12, so without those on one side no pixel can be a corner. It skips most of an
// image at high thresholds. Unsigned comparisons as saturated differences (SSE2 has none).
inline bool may_hold_corner(const uint8_t* q, const std::array<int, kCircle>& offsets,
                            const cv::v_uint8x16& threshold) {
  const cv::v_uint8x16 centre = cv::v_load(q);
  const cv::v_uint8x16 high = centre + threshold, low = centre - threshold;  // saturating
  const cv::v_uint8x16 p0 = cv::v_load(q + offsets[0]), p4 = cv::v_load(q + offsets[4]);
  const cv::v_uint8x16 p8 = cv::v_load(q + offsets[8]), p12 = cv::v_load(q + offsets[12]);
  // Non-zero where a pixel of {0, 8} and one of {4, 12} are brighter than high (darker than low).
  const cv::v_uint8x16 brighter =
      cv::v_min(cv::v_max(p0, p8) - high, cv::v_max(p4, p12) - high);
  const cv::v_uint8x16 darker = cv::v_min(low - cv::v_min(p0, p8), low - cv::v_min(p4, p12));
  return !cv::v_check_all(cv::v_max(brighter, darker) == cv::v_setzero_u8());
}

// Scores of the 16 pixels from q on; the pixels whose score is above the threshold get it in
// `row` and their columns (x0 + lane, lanes from first_lane on) appended to `columns`.
void score_16(const uint8_t* q, const std::array<int, kCircle>& offsets, const cv::v_uint8x16& threshold,
              int x0, int first_lane, uint8_t* row, std::vector<int>* columns) {
  const cv::v_uint8x16 centre = cv::v_load(q);
  // Saturated differences: how much brighter (darker) each circle pixel is, 0 if it is not.
  std::array<cv::v_uint8x16, kCircle> up, down;
  for (std::size_t k = 0; k < kCircle; ++k) {
    const cv::v_uint8x16 v = cv::v_load(q + offsets[k]);
    up[k] = v - centre;
    down[k] = centre - v;
  }
  // Minimum over arcs of 2, 4, then 8 + 1, from every start k.
  std::array<cv::v_uint8x16, kCircle> up2, down2, up4, down4;
  for (std::size_t k = 0; k < kCircle; ++k) {
    up2[k] = cv::v_min(up[k], up[(k + 1) % kCircle]);
    down2[k] = cv::v_min(down[k], down[(k + 1) % kCircle]);
  }
  for (std::size_t k = 0; k < kCircle; ++k) {
    up4[k] = cv::v_min(up2[k], up2[(k + 2) % kCircle]);
    down4[k] = cv::v_min(down2[k], down2[(k + 2) % kCircle]);
  }
  cv::v_uint8x16 score = cv::v_setzero_u8();
  for (std::size_t k = 0; k < kCircle; ++k) {
    const cv::v_uint8x16 up9 = cv::v_min(cv::v_min(up4[k], up4[(k + 4) % kCircle]), up[(k + 8) % kCircle]);
    const cv::v_uint8x16 down9 =
        cv::v_min(cv::v_min(down4[k], down4[(k + 4) % kCircle]), down[(k + 8) % kCircle]);
    score = cv::v_max(score, cv::v_max(up9, down9));
  }
  const cv::v_uint8x16 corner = score > threshold;
  int lanes = cv::v_signmask(corner) & ~((1 << first_lane) - 1);
  if (lanes == 0) return;
  alignas(16) std::array<uint8_t, 16> scores{};
  cv::v_store_aligned(scores.data(), score);
  while (lanes != 0) {
    const int lane = __builtin_ctz(static_cast<unsigned>(lanes));
    lanes &= lanes - 1;
    row[x0 + lane] = scores[static_cast<std::size_t>(lane)];
    columns->push_back(x0 + lane);
  }
}

}  // namespace

int fast_score(const cv::Mat& image, int x, int y) {
  if (image.type() != CV_8UC1 || x < kRadius || y < kRadius || x >= image.cols - kRadius ||
      y >= image.rows - kRadius) {
    throw Error("FAST: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                ") not 3 pixels inside a CV_8UC1 image");
  }
  return score_at(image.ptr<uint8_t>(y) + x, circle_offsets(image.step));
}

void detect_fast_corners(const cv::Mat& image, const cv::Rect& region, int threshold,
                         std::vector<FastCorner>* corners, FastWorkspace* workspace) {
  if (corners == nullptr || workspace == nullptr) throw Error("FAST: null output");
  if (image.type() != CV_8UC1) throw Error("FAST: expected a CV_8UC1 image");
  if (threshold < 1 || threshold > 254) throw Error("FAST: threshold must be in [1, 254]");
  const cv::Rect inner(kRadius, kRadius, image.cols - 2 * kRadius, image.rows - 2 * kRadius);
  if (region.width <= 0 || region.height <= 0 || (region & inner) != region) {
    throw Error("FAST: the region must lie 3 pixels inside the image");
  }
  corners->clear();
  const int w = region.width, h = region.height;
  const std::array<int, kCircle> offsets = circle_offsets(image.step);
  const cv::v_uint8x16 threshold_v = cv::v_setall_u8(static_cast<uint8_t>(threshold));

  // Three score rows, each with a zero column on both sides so the 3x3 test needs no bounds.
  const std::size_t stride = static_cast<std::size_t>(w) + 2;
  workspace->scores.assign(3 * stride, 0);
  auto score_row = [&](int y) { return workspace->scores.data() + static_cast<std::size_t>(y % 3) * stride + 1; };
  auto columns_of = [&](int y) -> std::vector<int>& { return workspace->candidates[y % 3]; };

  for (int y = 0; y <= h; ++y) {
    if (y < h) {
      uint8_t* row = score_row(y);
      std::fill(row - 1, row + w + 1, 0);
      std::vector<int>& columns = columns_of(y);
      columns.clear();
      const uint8_t* p = image.ptr<uint8_t>(region.y + y) + region.x;
      if (w >= 16) {
        int x = 0;
        for (; x + 16 <= w; x += 16) {
          if (may_hold_corner(p + x, offsets, threshold_v)) score_16(p + x, offsets, threshold_v, x, 0, row, &columns);
        }
        // The last partial block: the 16 pixels ending at the region's edge, lanes not yet done.
        if (x < w && may_hold_corner(p + w - 16, offsets, threshold_v)) {
          score_16(p + w - 16, offsets, threshold_v, w - 16, x - (w - 16), row, &columns);
        }
      } else {
        for (int x = 0; x < w; ++x) {
          const int s = score_at(p + x, offsets);
          if (s > threshold) {
            row[x] = static_cast<uint8_t>(s);
            columns.push_back(x);
          }
        }
      }
    }
    if (y == 0) continue;
    // Row y - 1 is complete with both neighbours: keep its strict 3x3 maxima.
    const int r = y - 1;
    const uint8_t* above = r > 0 ? score_row(r - 1) : nullptr;
    const uint8_t* centre = score_row(r);
    const uint8_t* below = y < h ? score_row(y) : nullptr;
    for (int x : columns_of(r)) {
      const int s = centre[x];
      if (s <= centre[x - 1] || s <= centre[x + 1]) continue;
      if (above != nullptr && (s <= above[x - 1] || s <= above[x] || s <= above[x + 1])) continue;
      if (below != nullptr && (s <= below[x - 1] || s <= below[x] || s <= below[x + 1])) continue;
      // OpenCV's response is the largest threshold at which the pixel is a corner.
      corners->push_back({region.x + x, region.y + r, static_cast<float>(s - 1)});
    }
  }
}

}  // namespace geoflow
