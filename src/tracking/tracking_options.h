// Every tunable of the tracker (flow, detection budget, stage 1 and 2, keyframe policy, loss),
// with defaults, range checks, and the mapping from the system configuration.
#pragma once

#include <cstdint>

#include "depth/depth_sampling.h"
#include "io/config.h"

namespace geoflow {

// When a new keyframe is made (see keyframe_policy.h).
struct KeyframePolicyOptions {
  double parallax_px = 10.0;       // mean rotation-compensated parallax to the keyframe
  double min_tracked_ratio = 0.5;  // tracked map points < this share of the keyframe's
  double max_interval_s = 0.5;     // at least this often
  int min_frames_between = 2;      // never more often, unless tracking is weak
  // A camera "lost most tracks" when fewer than this share of the tracks it had at the
  // keyframe survive (and it had at least min_camera_tracks then).
  double camera_lost_ratio = 0.3;
  int min_camera_tracks = 20;
  // Tracking is weak below this many map-point inliers: the frame gap rule is waived.
  int weak_tracking_inliers = 50;
};

struct TrackingOptions {
  // Pyramidal Lucas-Kanade (cv::calcOpticalFlowPyrLK).
  int klt_window = 21;  // odd, pixels
  int klt_levels = 3;   // pyramid levels above the image
  // Levels for flow that starts at a good prediction (a map point's projection; VINS-Fusion's
  // choice of 1 roughly halves the cost; a predicted track that fails there is retried with
  // klt_levels) and for the backward check, which starts where the track came from.
  int klt_predicted_levels = 1;
  int klt_backward_levels = 0;
  int klt_max_iterations = 30;
  double klt_epsilon = 0.01;             // stop when the update is below this (pixels)
  double klt_forward_backward_px = 1.0;  // the backward flow must come back within this
  double klt_min_eigen = 1e-4;           // OpenCV's minEigThreshold (flat patches fail)

  // Refinement of map-point tracks (patch_alignment.h): the patch of the image where
  // a track was anchored, warped by pose and depth, is aligned to the current image after the
  // flow. Frame-to-frame flow drifts (a random walk, plus a bias where the patch changes scale);
  // against the anchor the error stays bounded. A track is re-anchored where the predicted
  // patch scale leaves [1 / anchor_max_scale, anchor_max_scale] or the alignment fails.
  bool anchor_alignment = true;
  // Patch of 2 x this pixels square; from a configuration max(4, klt_window / 2).
  int anchor_half_size = 4;
  double anchor_min_zncc = 0.8;     // normalised cross-correlation an aligned patch must reach
  double anchor_max_scale = 1.25;

  // Track budget per camera: new features are detected when fewer than
  // detect_below_ratio * max_tracks_per_camera tracks survive, up to max_tracks_per_camera.
  int max_tracks_per_camera = 180;
  double detect_below_ratio = 0.7;
  // ... and, so that the local map's points are re-attached, when fewer than this share of
  // max_tracks_per_camera of a camera's tracks carry a map point (0: tracks alone decide).
  double reattach_below_ratio = 0.25;
  double min_track_distance_px = 15.0;  // mask radius around tracks, and spacing of new ones
  int border_px = 8;                    // keep-out margin from the image edge / fisheye circle

  // Stage 1 (3D -> 2D).
  double search_radius_px = 15.0;             // pose-guided flow may end at most this far from h_k
  double descriptor_search_radius_px = 15.0;  // window of the descriptor re-attachment
  double lost_search_radius_px = 40.0;        // ... while lost (prediction less certain)
  int descriptor_max_distance = 50;
  double descriptor_ratio = 0.8;
  double epipolar_threshold_deg = 0.5;     // cross-view check
  double reprojection_threshold_px = 3.0;  // motion-only BA inlier threshold (octave 0)
  int local_map_keyframes = 10;            // reference keyframe + its best covisible ones
  int motion_ba_rounds = 2;  // robust solve, reject, solve again (converges in ~2 iterations each)
  int motion_ba_iterations = 10;
  // Wall-clock cap of one motion-BA solve; 0 = none, so results never depend on the machine's
  // load (the iteration caps bound the work anyway).
  double motion_ba_max_time_s = 0.0;

  // Stage 2 (2D -> 2D) geometric check per camera.
  double stage2_threshold_deg = 0.5;  // bearing-to-epipolar-plane angle of an inlier
  int stage2_max_iterations = 200;    // RANSAC hypotheses at most
  int stage2_min_tracks = 12;         // fewer tracks in a camera are left unchecked
  double stage2_confidence = 0.999;

  // Tracking quality and loss.
  int min_tracked_per_camera = 15;  // below this a camera is reported lost
  int min_tracked_total = 30;       // map-point inliers below this: tracking is lost
  double max_coast_s = 1.0;         // IMU-only coasting while lost, then a new map

  // RGB-D depth of keypoints: valid range, holes and depth edges (depth_sampling.h).
  DepthValidity depth_validity;

  bool use_imu = true;
  double gravity_magnitude = kGravityMagnitude;
  uint64_t seed = 0;  // RANSAC draws (mixed with frame index and camera)
  int threads = 0;    // per-camera work: 0 = one thread per camera, 1 = inline

  KeyframePolicyOptions keyframe;
};

// Throws Error naming the option that is out of range.
void validate_tracking_options(const TrackingOptions& options);

// The system configuration's tracking, mapping (keyframe) and run settings; the rest default.
TrackingOptions tracking_options_from_config(const SystemConfig& config);

}  // namespace geoflow
