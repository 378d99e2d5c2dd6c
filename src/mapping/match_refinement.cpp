#include "mapping/match_refinement.h"

#include <algorithm>
#include <cmath>

#include "features/patch_alignment.h"

namespace geoflow {

std::optional<Eigen::Vector2d> refine_match(const CameraModel& model_i, const CameraModel& model_j,
                                            const SE3& T_cj_ci, const cv::Mat& image_i,
                                            const cv::Mat& image_j, double level_scale,
                                            const Eigen::Vector2d& uv_i, const Eigen::Vector2d& uv_j,
                                            double range_m, const MatchRefinementOptions& options) {
  if (image_i.empty() || image_j.empty() || image_i.type() != CV_8UC1 || image_j.type() != CV_8UC1 ||
      !(level_scale >= 1.0))
    return std::nullopt;
  // The warp between the views, from the full-resolution geometry (an affine map has no scale
  // of its own, so it holds on every pyramid level).
  Eigen::Matrix2d A;
  Eigen::Vector2d predicted;
  if (!predict_patch_warp(model_i, model_j, uv_i, range_m, T_cj_ci, &A, &predicted)) return std::nullopt;
  PatchAlignmentOptions o;
  o.half_size = options.half_size_px;
  o.max_shift_px = options.max_shift_px;
  o.min_zncc = options.min_zncc;
  if (!warp_within_range(A, o.min_warp_scale, o.max_warp_scale)) return std::nullopt;
  // Pixel centres: level pixel x covers full-resolution pixels [x s - 0.5, (x + 1) s - 0.5).
  const auto to_level = [level_scale](const Eigen::Vector2d& uv) {
    return ((uv.array() + 0.5) / level_scale - 0.5).matrix().eval();
  };
  Eigen::Vector2d uv = to_level(uv_j);
  if (align_warped_patch(image_i, to_level(uv_i), A, image_j, o, &uv) != PatchAlignment::kAligned) return std::nullopt;
  return ((uv.array() + 0.5) * level_scale - 0.5).matrix().eval();
}

}  // namespace geoflow
