// Descriptors for matching between rig cameras whose optical axes are far apart (e.g. 90 deg,
// overlapping only at their image edges): camera j's image re-rendered in camera i's pixels.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "camera/camera_model.h"
#include "features/feature_types.h"
#include "features/frontend.h"

namespace geoflow {

// Why: a patch seen near the left edge of one pinhole and the right edge of another one turned
// 90 deg is sheared in opposite directions off the image's middle row (tens of degrees at a
// 100+ deg field of view), so ORB descriptors of the two views rarely match. Warped by the
// rotation between the cameras, camera j's view of the patch has camera i's distortion; the
// lever arm between them only moves where points land (by depth), which the epipolar test on
// the original bearings handles.
// Epipolar search of RotatedView::search_range.
struct EpipolarSearchOptions {
  double min_range_m = 0.3, max_range_m = 20.0;  // along camera i's ray
  int half_patch_px = 5;                         // at octave 0; grows with the keypoint's scale
  double min_zncc = 0.9;                         // best score
  double min_zncc_margin = 0.1;                  // over the best score > 3 px away (uniqueness)
  double min_patch_std = 4.0;                    // grey levels: no search on flat patches
};

class RotatedView {
 public:
  // The remap of camera j's image into camera i's pixel grid for the rotation R_ci_cj.
  RotatedView(const CameraModel& model_i, const CameraModel& model_j, const Eigen::Matrix3d& R_ci_cj);

  // image_j (CV_8UC1, camera j's size) seen with camera i's geometry; pixels of i that j does
  // not see repeat j's nearest border pixel.
  cv::Mat warp(const cv::Mat& image_j) const;

  // Descriptors of camera j's keypoints on warp(image_j), at the pixels of camera i their
  // bearings (in camera j) point to; one row per keypoint, in order. valid[k] is false where the
  // bearing is zero or lies outside camera i's image. Throws what frontend.describe throws.
  cv::Mat describe(const FeatureFrontend& frontend, const cv::Mat& image_j, const std::vector<Keypoint>& keypoints_j,
                   const std::vector<Eigen::Vector3d>& bearings_j, std::vector<bool>* valid) const;

  // Range along camera i's bearing f_i (unit) of the point its keypoint at uv_i sees, found by
  // comparing (zero-mean normalised cross-correlation) camera i's patch there with the patches
  // of warped_j = warp(image_j) along the epipolar curve uv(r) = project_i(r f_i - c_j) (c_j:
  // camera j's centre in camera i; the warp removed the rotation, so the patches have the same
  // geometry up to the small perspective change of the lever arm). Empty without a unique
  // match. This finds points whose keypoint camera j's detector did not repeat, which at the
  // image edges is most of them.
  std::optional<double> search_range(const cv::Mat& image_i, const cv::Mat& warped_j, const Eigen::Vector2d& uv_i,
                                     float keypoint_scale, const Eigen::Vector3d& f_i, const Eigen::Vector3d& c_j,
                                     const EpipolarSearchOptions& options) const;

 private:
  const CameraModel& model_i_;
  Eigen::Matrix3d R_ci_cj_;
  cv::Mat map_x_, map_y_;  // CV_32F, camera i's size: pixel of j each pixel of i samples
  int width_j_ = 0, height_j_ = 0;
};

}  // namespace geoflow
