// Stage 1 of the tracker (3D -> 2D): flow seeds at the projections h_k(T_w_b_pred, P_w) of
// tracked map points with a bounded search, descriptor re-attachment of local-map points that
// are not tracked, the cross-view epipolar check, and the motion-only BA input/outlier rules.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "backend/motion_only_ba.h"
#include "camera/rig.h"
#include "features/frontend.h"
#include "geometry/se3.h"
#include "tracking/local_map.h"
#include "tracking/tracking_options.h"

namespace geoflow {

// Where each previous-frame track of camera k should start its flow. Tracks linked to a point
// of `local` that projects inside the image start at that projection (guided[i] = 1,
// predicted[i] = the projection); the others start at fallback[i] (guided[i] = 0).
void guided_flow_seeds(const Rig& rig, std::size_t camera, const SE3& T_w_b_pred,
                       const LocalMap& local, const std::vector<MapPointId>& point_ids,
                       const std::vector<Eigen::Vector2f>& fallback,
                       std::vector<Eigen::Vector2f>* seeds, std::vector<uint8_t>* guided,
                       std::vector<Eigen::Vector2f>* predicted);

// Seeds for tracks without a map point: the previous pixel's bearing turned by the camera's
// rotation R_cur_prev (p_cur = R p_prev + t; translation unknown) and projected again; the
// previous pixel itself where that fails or leaves the image.
std::vector<Eigen::Vector2f> rotation_compensated_seeds(
    const CameraModel& model, const Eigen::Matrix3d& R_cur_prev,
    const std::vector<Eigen::Vector2f>& uv_prev);

// The bounded search: a guided flow result is kept only within `radius_px` of its prediction.
bool within_search_radius(const Eigen::Vector2f& result, const Eigen::Vector2f& predicted,
                          double radius_px);

// A local-map point that is predicted inside camera k's image but not tracked there.
struct ProjectedPoint {
  int local_index = 0;  // into LocalMap::points()
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
};

// The points of `local` (except those in `tracked`, sorted ascending) that project into camera
// k at T_w_b_pred inside the valid region (`valid_mask`, 255 = usable), in front of the camera,
// within 0.8 x min_distance .. 1.2 x max_distance of it and seen at less than 60 deg from their
// mean viewing direction (ORB-SLAM's frustum test; skipped where the statistics are unset).
std::vector<ProjectedPoint> project_local_points(const Rig& rig, std::size_t camera,
                                                 const SE3& T_w_b_pred, const LocalMap& local,
                                                 const std::vector<MapPointId>& tracked,
                                                 const cv::Mat& valid_mask);

// Descriptor search of the projected points against this frame's detections, in windows of
// radius_px around the projections. Returns (index into `projected`, detection index) pairs,
// each detection used at most once. Points without a descriptor are skipped.
std::vector<std::pair<int, int>> reattach_by_descriptor(
    const FeatureFrontend& frontend, const LocalMap& local,
    const std::vector<ProjectedPoint>& projected, const FeatureSet& detections, double radius_px,
    double max_distance, double ratio);

// One map-point observation of the current frame for the cross-view check.
struct CrossViewObservation {
  MapPointId point = kNoMapPoint;
  int camera = 0;
  int index = 0;  // keypoint index in that camera
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double prediction_error_px = 0.0;  // distance to h_k(T_w_b_pred, P_w), breaks ties
};

// For every map point observed in two or more cameras: each pair must satisfy the epipolar
// constraint of the rig (bearings, Rig::T_ci_cj, angle <= threshold_rad, rays meeting in front).
// While a point has an inconsistent pair, the observation in the most inconsistent pairs (then
// the larger prediction error, then the higher camera) is rejected. Returns the indices into
// `observations` rejected, ascending. Observations whose pixel does not back-project are
// rejected too.
std::vector<int> cross_view_epipolar_check(const Rig& rig,
                                           const std::vector<CrossViewObservation>& observations,
                                           double threshold_rad);

// BaOptions for motion-only BA from the tracking options: pixel sigma 1 at octave 0, inlier
// rejection at reprojection_threshold_px (outlier chi-square of 2 dof = threshold^2).
BaOptions motion_ba_options(const TrackingOptions& options, double scale_factor);

}  // namespace geoflow
