// Sub-pixel position of a descriptor match between two overlapping rig cameras: camera i's
// patch, warped into camera j by the pair's geometry at the match's range, aligned in camera j.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "camera/camera_model.h"
#include "geometry/se3.h"

namespace geoflow {

// Why: keypoints sit on their pyramid level's pixel grid (up to 3.6 px at level 0 on the 8th
// level), and a match between two cameras inherits that error as disparity. On the KITTI piece
// the raw matches were off by 0.5 px (level 0) to 1.3 px (level 7) against dense stereo, which at
// 5-15 px of disparity (40-80 m) is a depth error of 10-25 %; the far points then set a scale
// that grew ~8 % over 5 s. ORB-SLAM refines its stereo matches by a 1D SAD search for the same
// reason.
struct MatchRefinementOptions {
  bool enabled = true;
  int half_size_px = 4;        // on the keypoint's pyramid level
  double max_shift_px = 2.0;   // from the match, on the keypoint's pyramid level
  double min_zncc = 0.8;
};

// The position in camera j (full-resolution pixels) of camera i's keypoint at uv_i, the match at
// uv_j seeing a point at range_m along camera i's ray; T_cj_ci maps camera i's coordinates into
// camera j's. image_i and image_j (8-bit gray) are the pyramid level of the keypoint, level_scale
// times smaller than the full images (1: the full images): the patch and the shift are in that
// level's pixels, as the keypoint was found there. Empty when the patch is flat, leaves an image,
// moves further than allowed or does not look alike (a doubtful match).
std::optional<Eigen::Vector2d> refine_match(const CameraModel& model_i, const CameraModel& model_j,
                                            const SE3& T_cj_ci, const cv::Mat& image_i,
                                            const cv::Mat& image_j, double level_scale,
                                            const Eigen::Vector2d& uv_i, const Eigen::Vector2d& uv_j,
                                            double range_m, const MatchRefinementOptions& options);

}  // namespace geoflow
