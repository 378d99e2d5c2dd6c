// Depth sources: reading an RGB-D depth image at a keypoint, only where it measures one surface.
// A Kinect-like sensor leaves holes, mixes fore- and background at depth edges, and degrades with range.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camera/camera_model.h"

namespace geoflow {

struct DepthValidity {
  double min_depth_m = 0.1;
  double max_depth_m = 8.0;
  // Neighbourhood (2 r + 1 square) that must be free of holes and of depth edges: structured
  // light measures nothing beside an occluding edge and interpolates across it, so a keypoint
  // there (corners sit on edges) gets a depth of neither surface. 0 (the default): only the
  // pixel itself must hold a measurement. Measured with 2: TUM fr1/rpy first 10 s, seeds 0/1/2,
  // ATE 5.8 / 5.9 / 4.6 cm against 4.1 / 4.3 / 5.0 cm with 0; simulated room-rgbd 0.90 against
  // 0.79 cm (room-rgbd-inertial 0.54 against 0.73 cm): the points it removes carried more than
  // their wrong depths cost, which motion-only and local BA down-weight as outliers anyway.
  int edge_radius_px = 0;
  // A depth edge: along a row, a column or a diagonal through the pixel, the inverse depth at
  // +-1 .. +-r departs from a straight line through the centre by more than this share of the
  // centre's inverse depth. A plane's inverse depth is linear in the pixel coordinates, so slanted
  // surfaces (a floor seen at a grazing angle) pass and only discontinuities fail.
  double max_relative_step = 0.05;
};

// The depth (metres along the camera's z axis) at pixel uv of a CV_32FC1 depth image (0 = no
// measurement), or 0 where uv is outside the image, the depth is outside the valid range, or the
// neighbourhood holds a hole or a depth edge. Empty or non-CV_32FC1 images give 0.
float sample_valid_depth(const cv::Mat& depth, const Eigen::Vector2f& uv, const DepthValidity& validity);

// The same for a depth image taken while the camera was turned by R_depth_image (p_depth =
// R p_image) from where it was at the colour image (registered to it, a few milliseconds apart):
// uv's ray is looked up where it was at the depth image's time and its depth is given along the
// image's z axis. The translation over those milliseconds is left out (millimetres at hand-held
// speeds, against pixels of rotation). The identity gives sample_valid_depth(depth, uv, ...).
float sample_valid_depth(const cv::Mat& depth, const CameraModel& model, const Eigen::Matrix3d& R_depth_image,
                         const Eigen::Vector2f& uv, const DepthValidity& validity);

// R_depth_image for a depth image dt_depth_s seconds after the colour image, from the camera's
// rotation R_cur_prev (p_cur = R p_prev) over the dt_s seconds before it (constant angular rate).
Eigen::Matrix3d depth_image_rotation(const Eigen::Matrix3d& R_cur_prev, double dt_s, double dt_depth_s);

}  // namespace geoflow
