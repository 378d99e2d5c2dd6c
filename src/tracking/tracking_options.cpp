#include "tracking/tracking_options.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

void require(bool ok, const char* name, const std::string& rule) {
  if (!ok) throw Error(std::string("tracking option ") + name + " " + rule);
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

void validate_tracking_options(const TrackingOptions& o) {
  require(o.klt_window >= 3 && o.klt_window % 2 == 1, "klt_window", "must be odd and >= 3");
  require(o.klt_levels >= 0 && o.klt_levels <= 8, "klt_levels", "must be in [0, 8]");
  require(o.klt_predicted_levels >= 0 && o.klt_predicted_levels <= 8, "klt_predicted_levels",
          "must be in [0, 8]");
  require(o.klt_backward_levels >= 0 && o.klt_backward_levels <= 8, "klt_backward_levels",
          "must be in [0, 8]");
  require(o.klt_max_iterations >= 1, "klt_max_iterations", "must be >= 1");
  require(finite_positive(o.klt_epsilon), "klt_epsilon", "must be > 0");
  require(finite_positive(o.klt_forward_backward_px), "klt_forward_backward_px", "must be > 0");
  require(std::isfinite(o.klt_min_eigen) && o.klt_min_eigen >= 0.0, "klt_min_eigen",
          "must be >= 0");
  require(o.anchor_half_size >= 2 && o.anchor_half_size <= 16, "anchor_half_size",
          "must be in [2, 16]");
  require(o.anchor_min_zncc >= -1.0 && o.anchor_min_zncc <= 1.0, "anchor_min_zncc",
          "must be in [-1, 1]");
  require(o.anchor_max_scale > 1.0 && o.anchor_max_scale <= 2.0, "anchor_max_scale",
          "must be in (1, 2]");
  require(o.max_tracks_per_camera >= 1, "max_tracks_per_camera", "must be >= 1");
  require(o.detect_below_ratio > 0.0 && o.detect_below_ratio <= 1.0, "detect_below_ratio",
          "must be in (0, 1]");
  require(o.reattach_below_ratio >= 0.0 && o.reattach_below_ratio <= 1.0, "reattach_below_ratio",
          "must be in [0, 1]");
  require(std::isfinite(o.min_track_distance_px) && o.min_track_distance_px >= 0.0,
          "min_track_distance_px", "must be >= 0");
  require(o.border_px >= 0, "border_px", "must be >= 0");
  require(finite_positive(o.search_radius_px), "search_radius_px", "must be > 0");
  require(finite_positive(o.descriptor_search_radius_px), "descriptor_search_radius_px",
          "must be > 0");
  require(finite_positive(o.lost_search_radius_px), "lost_search_radius_px", "must be > 0");
  require(o.descriptor_max_distance >= 0, "descriptor_max_distance", "must be >= 0");
  require(o.descriptor_ratio > 0.0 && o.descriptor_ratio <= 1.0, "descriptor_ratio",
          "must be in (0, 1]");
  require(o.epipolar_threshold_deg > 0.0 && o.epipolar_threshold_deg < 45.0,
          "epipolar_threshold_deg", "must be in (0, 45)");
  require(finite_positive(o.reprojection_threshold_px), "reprojection_threshold_px", "must be > 0");
  require(o.local_map_keyframes >= 1, "local_map_keyframes", "must be >= 1");
  require(o.motion_ba_rounds >= 1, "motion_ba_rounds", "must be >= 1");
  require(o.motion_ba_iterations >= 1, "motion_ba_iterations", "must be >= 1");
  require(std::isfinite(o.motion_ba_max_time_s) && o.motion_ba_max_time_s >= 0.0,
          "motion_ba_max_time_s", "must be >= 0");
  require(o.stage2_threshold_deg > 0.0 && o.stage2_threshold_deg < 45.0, "stage2_threshold_deg",
          "must be in (0, 45)");
  require(o.stage2_max_iterations >= 1, "stage2_max_iterations", "must be >= 1");
  require(o.stage2_min_tracks >= 8, "stage2_min_tracks", "must be >= 8 (the 8-point fallback)");
  require(o.stage2_confidence > 0.0 && o.stage2_confidence < 1.0, "stage2_confidence",
          "must be in (0, 1)");
  require(o.min_tracked_per_camera >= 0, "min_tracked_per_camera", "must be >= 0");
  require(o.min_tracked_total >= 1, "min_tracked_total", "must be >= 1");
  require(std::isfinite(o.max_coast_s) && o.max_coast_s >= 0.0, "max_coast_s", "must be >= 0");
  require(finite_positive(o.gravity_magnitude), "gravity_magnitude", "must be > 0");
  require(o.threads >= 0, "threads", "must be >= 0");
  const KeyframePolicyOptions& k = o.keyframe;
  require(finite_positive(k.parallax_px), "keyframe.parallax_px", "must be > 0");
  require(k.min_tracked_ratio >= 0.0 && k.min_tracked_ratio <= 1.0, "keyframe.min_tracked_ratio",
          "must be in [0, 1]");
  require(finite_positive(k.max_interval_s), "keyframe.max_interval_s", "must be > 0");
  require(k.min_frames_between >= 1, "keyframe.min_frames_between", "must be >= 1");
  require(k.camera_lost_ratio >= 0.0 && k.camera_lost_ratio <= 1.0, "keyframe.camera_lost_ratio",
          "must be in [0, 1]");
  require(k.min_camera_tracks >= 0, "keyframe.min_camera_tracks", "must be >= 0");
  require(k.weak_tracking_inliers >= 0, "keyframe.weak_tracking_inliers", "must be >= 0");
}

TrackingOptions tracking_options_from_config(const SystemConfig& config) {
  TrackingOptions o;
  const TrackingConfig& t = config.tracking;
  o.klt_window = t.klt_window;
  o.klt_levels = t.klt_levels;
  o.klt_max_iterations = t.klt_max_iterations;
  o.klt_forward_backward_px = t.klt_forward_backward_px;
  o.anchor_alignment = t.anchor_alignment;
  // The anchor patch spans about the flow window (itself derived from the focal length): 8 x 8
  // for the small fisheyes' 5-9 px windows, 20 x 20 for EuRoC-sized pinholes' 21 px. With 8 x 8
  // on those, room-stereo's stereo-inertial ATE was 2.2 cm (1.4 cm flow only, 1.6 cm with 20 x 20);
  // with 20 x 20 on the 5-camera rig's 9 px window, 0.55 cm (0.31 cm with 8 x 8).
  o.anchor_half_size = std::max(4, t.klt_window / 2);
  o.epipolar_threshold_deg = t.epipolar_threshold_deg;
  o.reprojection_threshold_px = t.reprojection_threshold_px;
  o.search_radius_px = t.search_radius_px;
  o.descriptor_search_radius_px = t.search_radius_px;
  o.descriptor_max_distance = t.descriptor_max_distance;
  o.descriptor_ratio = t.descriptor_ratio;
  o.min_tracked_per_camera = t.min_tracked_per_camera;
  o.min_tracked_total = t.min_tracked_total;
  o.max_tracks_per_camera = t.max_tracks_per_camera;
  o.reattach_below_ratio = t.reattach_below_ratio;
  o.local_map_keyframes = config.mapping.local_window_size;
  o.keyframe.parallax_px = config.mapping.keyframe_parallax_px;
  o.keyframe.max_interval_s = config.mapping.keyframe_max_interval_s;
  o.keyframe.min_tracked_ratio = config.mapping.keyframe_min_tracked_ratio;
  o.use_imu = config.imu.use_imu;
  o.depth_validity.min_depth_m = config.depth.min_depth_m;
  o.depth_validity.max_depth_m = config.depth.max_depth_m;
  o.gravity_magnitude = config.imu.gravity_magnitude;
  o.seed = static_cast<uint64_t>(config.run.seed);
  // Per-camera work is independent and merged in camera order, so threads never change results.
  o.threads = config.run.threads;
  validate_tracking_options(o);
  return o;
}

}  // namespace geoflow
