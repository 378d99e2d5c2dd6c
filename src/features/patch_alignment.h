// Drift-free refinement of a feature track against the image where it began (SVO's feature
// alignment): the anchor patch, warped by the affine map that pose and depth predict, is aligned
// to the current image, so track error no longer adds up frame after frame as flow's does.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camera/camera_model.h"
#include "geometry/se3.h"

namespace geoflow {

struct PatchAlignmentOptions {
  int half_size = 4;           // the patch is 2 x half_size pixels square
  int max_iterations = 10;     // Gauss-Newton steps
  double epsilon_px = 0.01;    // stop when the step is below this
  double max_shift_px = 3.0;   // the result may end at most this far from where it started
  double min_zncc = 0.8;       // normalised cross-correlation of the aligned patches
  double min_warp_scale = 0.7;  // singular values of the predicted warp must lie in
  double max_warp_scale = 1.4;  // [min, max]: beyond, the anchor is too far from this view
};

// The affine map d uv_cur / d uv_anchor at the anchor pixel of a point at range_m along the
// anchor pixel's ray, for a surface patch perpendicular to that ray (its neighbours are taken at
// the same range), and the point's pixel in the current camera. T_cur_anchor maps anchor-camera
// coordinates into the current camera's. False when a probe does not (un)project.
bool predict_patch_warp(const CameraModel& anchor_model, const CameraModel& current_model,
                        const Eigen::Vector2d& uv_anchor, double range_m,
                        const SE3& T_cur_anchor, Eigen::Matrix2d* A_cur_anchor,
                        Eigen::Vector2d* uv_cur);

// True when both singular values of the warp lie in [min_scale, max_scale].
bool warp_within_range(const Eigen::Matrix2d& A_cur_anchor, double min_scale, double max_scale);

enum class PatchAlignment {
  kAligned,
  kOutOfImage,  // a patch left its image
  kFlat,        // too little texture to fix the position
  kDiverged,    // no convergence, or moved beyond max_shift_px
  kPoorMatch,   // converged, but the patches do not look alike (occlusion, a wrong track)
};
const char* patch_alignment_name(PatchAlignment result);

// Aligns the anchor patch (8-bit `anchor_image` around uv_anchor, sampled through A_cur_anchor^-1
// onto the current pixel grid) to the 8-bit `current_image` around *uv_cur (the start, e.g. the
// flow's result): translation and a brightness offset, inverse-compositional Gauss-Newton with
// bilinear sampling. Pixel centres are integers (OpenCV's convention). On kAligned *uv_cur is
// the anchor pixel's position in the current image; otherwise it is left unchanged.
PatchAlignment align_warped_patch(const cv::Mat& anchor_image, const Eigen::Vector2d& uv_anchor,
                                  const Eigen::Matrix2d& A_cur_anchor,
                                  const cv::Mat& current_image,
                                  const PatchAlignmentOptions& options, Eigen::Vector2d* uv_cur);

}  // namespace geoflow
