// A uniform-cell spatial index over one image's keypoints, answering "which keypoints lie within
// r pixels of (u, v), on these octaves" for guided (projection) search.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "features/feature_types.h"

namespace geoflow {

class KeypointGrid {
 public:
  KeypointGrid() = default;
  // width/height: the image size; <= 0 takes the bounding box of the keypoints.
  KeypointGrid(const std::vector<Keypoint>& keypoints, int width, int height,
               float cell_size = 16.0f);

  // Indices (ascending) of keypoints with |uv - centre| <= radius and octave in range.
  std::vector<int> query(const Eigen::Vector2f& centre, float radius, int min_octave = 0,
                         int max_octave = std::numeric_limits<int>::max()) const;

  std::size_t size() const { return keypoints_.size(); }

 private:
  int cell_of(float coordinate, int cells) const;

  std::vector<Keypoint> keypoints_;
  std::vector<std::vector<int>> cells_;  // row-major, cols_ x rows_
  int cols_ = 0;
  int rows_ = 0;
  float cell_size_ = 16.0f;
};

}  // namespace geoflow
