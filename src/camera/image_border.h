// Walks the border of a camera image (grown by a margin) so models can derive their field of
// view from the pixels they must cover: the largest angle any border pixel maps to.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>

namespace geoflow {

// Largest value of f over the border of the pixel area [-0.5 - margin, size - 0.5 + margin],
// sampled every pixel along each edge, corners included.
inline double max_over_image_border(int width, int height, double margin,
                                    const std::function<double(const Eigen::Vector2d&)>& f) {
  const double u0 = -0.5 - margin, u1 = width - 0.5 + margin;
  const double v0 = -0.5 - margin, v1 = height - 0.5 + margin;
  double best = f(Eigen::Vector2d(u0, v0));
  const int nu = static_cast<int>(std::ceil(u1 - u0));
  const int nv = static_cast<int>(std::ceil(v1 - v0));
  for (int i = 0; i <= nu; ++i) {
    const double u = std::min(u1, u0 + i);
    best = std::max({best, f(Eigen::Vector2d(u, v0)), f(Eigen::Vector2d(u, v1))});
  }
  for (int i = 0; i <= nv; ++i) {
    const double v = std::min(v1, v0 + i);
    best = std::max({best, f(Eigen::Vector2d(u0, v)), f(Eigen::Vector2d(u1, v))});
  }
  return best;
}

}  // namespace geoflow
