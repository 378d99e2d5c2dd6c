// New map points for a keyframe: from feature tracks seen in several keyframes, from descriptor
// matches between overlapping cameras of the same keyframe (metric, stereo-like), and from depth.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "camera/rig.h"
#include "features/frontend.h"
#include "geometry/triangulation.h"
#include "map/map.h"
#include "mapping/match_refinement.h"
#include "mapping/rotated_view.h"

namespace geoflow {

struct TriangulatorOptions {
  double min_parallax_deg = 1.0;              // tracks over keyframes
  double min_cross_camera_parallax_deg = 0.3;  // rays of two rig cameras (short baselines)
  // Reprojection test in every observing camera: |e|^2 <= chi2 (sigma0 * keypoint scale)^2.
  double sigma0_px = 1.0;
  double max_reprojection_chi2 = 5.991;
  double min_range_m = 0.1;                   // from every observing camera centre
  double max_range_m = 100.0;
  // Cross-camera matching: epipolar angle on bearings, descriptor distance (<= 0: the
  // front-end's strict threshold) and Lowe ratio among the epipolar candidates.
  double epipolar_threshold_deg = 0.5;
  double max_descriptor_distance = 0.0;
  double descriptor_ratio = 0.8;
  // Pinhole pairs whose optical axes are further apart than this match camera j's keypoints
  // described on its image warped into camera i's geometry (RotatedView), when the images are
  // given. Not fisheye pairs: on corridor-loop-rig3 (three fisheyes) the start at rest it gave
  // made the lap without loop closure 0.31 m instead of 0.14 m (scale 0.972 against 0.993: the
  // few edge points fixed a metric scale the IMU then kept).
  double rotated_view_min_axis_angle_deg = 30.0;
  // On those pairs, camera i's keypoints that found no match are searched along their
  // epipolar curve in camera j's warped image (RotatedView::search_range): a point observed by
  // camera i alone, at the range the search found (like a depth camera's point).
  bool epipolar_search = true;
  EpipolarSearchOptions search;
  // New points of near-parallel pinhole pairs: camera j's keypoint refined to sub-pixel on the
  // keypoint's pyramid level (given images). On the KITTI piece the disparity error against dense
  // stereo fell from 0.68 to 0.20 px (median absolute) and the ATE from 1.42 to 1.12 m. Not on
  // fisheye pairs: on corridor-loop-rig3 the ranges improved (interquartile 12.6 -> 3.7 %) but the
  // loop-closed lap came out at 0.137 m instead of 0.039 m (scale 0.987), not understood yet.
  MatchRefinementOptions match_refinement;
  // RGB-D: depths outside this range are not used.
  double min_depth_m = 0.1;
  double max_depth_m = 8.0;
};

struct TriangulationStats {
  int tracks_tried = 0;
  int track_points = 0;        // new points from tracks
  int track_attached = 0;      // keypoints attached to a point their track already had
  int rejected_parallax = 0;
  int rejected_geometry = 0;   // reprojection, range or cheirality
  int cross_camera_matches = 0;
  int cross_camera_points = 0;
  int cross_camera_attached = 0;
  int cross_camera_rotated_pairs = 0;  // pairs matched on rotated views
  int cross_camera_searched_points = 0;  // new points of the epipolar search (one observation)
  int cross_camera_refined = 0;    // matches refined to sub-pixel before their point was made
  int cross_camera_unrefined = 0;  // matches whose patches did not align: no point
  int depth_points = 0;
  void add(const TriangulationStats& o);
};

class Triangulator {
 public:
  // frontend may be nullptr (no cross-camera descriptor matching then). Finds the overlapping
  // camera pairs of the rig once (Rig::cameras_overlap both ways). Throws Error for a null rig.
  Triangulator(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
               const TriangulatorOptions& options = TriangulatorOptions());

  // Feature tracks of keyframe kf's unassociated keypoints: when the same track already has a
  // good point in one of `others`, the keypoint is attached to it (if it reprojects); otherwise
  // the track's unassociated observations in kf and `others` are triangulated (>= 2 keyframes,
  // min parallax, reprojection/range/cheirality in every view; a failing view is dropped once
  // and the rest retried). Returns the new points' ids. Caller holds the map lock.
  std::vector<MapPointId> triangulate_tracks(Map* map, KeyFrameId kf,
                                             const std::vector<KeyFrameId>& others,
                                             TriangulationStats* stats = nullptr) const;

  // Descriptor matches between overlapping cameras (i < j) of kf along the epipolar constraint
  // (mutual best, ratio test): a match whose camera-i keypoint has a point attaches camera j's
  // keypoint to it; two unassociated keypoints make a new point (metric: the baseline is the
  // rig's). Returns the new points' ids. With the keyframe's images (one per camera), pairs far
  // from parallel compare camera i's descriptors with camera j's re-described in camera i's
  // geometry (RotatedView): raw descriptors rarely match across 90 deg.
  std::vector<MapPointId> triangulate_across_cameras(Map* map, KeyFrameId kf,
                                                     TriangulationStats* stats = nullptr,
                                                     const std::vector<cv::Mat>* images = nullptr) const;

  // A point for every unassociated keypoint with valid depth (RGB-D), back-projected along its
  // bearing to that depth on the camera z axis.
  std::vector<MapPointId> points_from_depth(Map* map, KeyFrameId kf,
                                            TriangulationStats* stats = nullptr) const;

  // Re-triangulates a point from all its observations (e.g. after new ones were attached
  // without a bundle adjustment); keeps the old position and returns false when the new one
  // fails the reprojection test in some view.
  bool refine_point(Map* map, MapPointId pid) const;

  // Whether P_w reprojects within the chi-square bound at keypoint (camera, keypoint) of kf and
  // lies within the range limits in front of that camera.
  bool reprojects(const KeyFrame& kf, int camera, int keypoint, const Eigen::Vector3d& P_w) const;

  const std::vector<std::pair<int, int>>& overlapping_pairs() const { return overlapping_pairs_; }
  bool has_overlap() const { return !overlapping_pairs_.empty(); }
  const TriangulatorOptions& options() const { return options_; }

 private:
  MapPointId create_point(Map* map, KeyFrameId kf, const Eigen::Vector3d& P_w,
                          const std::vector<PointObservation>& observations) const;
  void search_epipolar(Map* map, KeyFrameId kf, int ci, int cj, const RotatedView& view, const cv::Mat& image_i,
                       const cv::Mat& image_j, const std::vector<Eigen::Vector3d>& bearings_i,
                       std::vector<MapPointId>* created, TriangulationStats* stats) const;

  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend* frontend_;
  TriangulatorOptions options_;
  std::vector<std::pair<int, int>> overlapping_pairs_;
  std::vector<std::shared_ptr<const RotatedView>> pair_views_;  // per pair; null: near parallel
  std::vector<bool> pair_refined_;  // per pair: matches refined to sub-pixel (match_refinement)
};

}  // namespace geoflow
