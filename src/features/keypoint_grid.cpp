#include "features/keypoint_grid.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace geoflow {

KeypointGrid::KeypointGrid(const std::vector<Keypoint>& keypoints, int width, int height,
                           float cell_size)
    : keypoints_(keypoints), cell_size_(cell_size) {
  if (!(cell_size > 0.0f) || !std::isfinite(cell_size)) {
    throw Error("KeypointGrid: cell size must be positive and finite");
  }
  float max_u = static_cast<float>(width), max_v = static_cast<float>(height);
  if (width <= 0 || height <= 0) {
    max_u = max_v = 1.0f;
    for (const Keypoint& kp : keypoints_) {
      max_u = std::max(max_u, kp.uv.x() + 1.0f);
      max_v = std::max(max_v, kp.uv.y() + 1.0f);
    }
  }
  cols_ = std::max(1, static_cast<int>(std::ceil(max_u / cell_size_)));
  rows_ = std::max(1, static_cast<int>(std::ceil(max_v / cell_size_)));
  cells_.assign(static_cast<std::size_t>(cols_) * rows_, {});
  for (std::size_t i = 0; i < keypoints_.size(); ++i) {
    const Eigen::Vector2f& uv = keypoints_[i].uv;
    if (!uv.allFinite()) continue;  // never retrievable
    const int cx = cell_of(uv.x(), cols_), cy = cell_of(uv.y(), rows_);
    cells_[static_cast<std::size_t>(cy) * cols_ + cx].push_back(static_cast<int>(i));
  }
}

int KeypointGrid::cell_of(float coordinate, int cells) const {
  // Pixel centres start at 0, so pixel -0.5 .. cell_size-0.5 is cell 0; clamp the outside.
  const float c = std::floor((coordinate + 0.5f) / cell_size_);
  if (!(c >= 0.0f)) return 0;
  return std::min(cells - 1, static_cast<int>(c));
}

std::vector<int> KeypointGrid::query(const Eigen::Vector2f& centre, float radius, int min_octave,
                                     int max_octave) const {
  std::vector<int> found;
  if (!centre.allFinite() || !(radius >= 0.0f) || !std::isfinite(radius)) return found;
  const int x0 = cell_of(centre.x() - radius, cols_), x1 = cell_of(centre.x() + radius, cols_);
  const int y0 = cell_of(centre.y() - radius, rows_), y1 = cell_of(centre.y() + radius, rows_);
  const float r2 = radius * radius;
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      for (int i : cells_[static_cast<std::size_t>(cy) * cols_ + cx]) {
        const Keypoint& kp = keypoints_[static_cast<std::size_t>(i)];
        if (kp.octave < min_octave || kp.octave > max_octave) continue;
        if ((kp.uv - centre).squaredNorm() <= r2) found.push_back(i);
      }
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace geoflow
