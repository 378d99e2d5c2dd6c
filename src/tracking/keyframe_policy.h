// When the tracker asks for a new keyframe: enough parallax since the last one, too few of its
// map points still tracked, too long since it, or a camera that lost most of its tracks.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "camera/camera_model.h"
#include "tracking/tracking_options.h"

namespace geoflow {

enum class KeyframeReason { kNone, kParallax, kTrackedRatio, kInterval, kCameraLost };
const char* keyframe_reason_name(KeyframeReason reason);

struct KeyframePolicyInput {
  int frames_since_keyframe = 0;
  double seconds_since_keyframe = 0.0;
  double mean_parallax_px = 0.0;  // over tracks shared with the keyframe (rotation-compensated)
  int tracked_map_points = 0;     // map-point inliers of this frame
  int reference_map_points = 0;   // map points of the reference keyframe
  // Per camera: tracks it had at the keyframe and how many of those are still tracked.
  std::vector<int> camera_tracks_at_keyframe;
  std::vector<int> camera_tracks_surviving;
};

struct KeyframeDecision {
  bool make = false;
  KeyframeReason reason = KeyframeReason::kNone;
};

// Rules in order: interval, tracked ratio, camera lost, parallax; none fires within
// min_frames_between frames of the keyframe unless tracking is weak
// (tracked_map_points < weak_tracking_inliers).
KeyframeDecision decide_keyframe(const KeyframePolicyInput& input,
                                 const KeyframePolicyOptions& options);

// Mean distance between uv_cur[i] and the keyframe pixel uv_kf[i] turned into the current view
// by the camera rotation R_cur_kf (p_cur = R p_kf + t), so that pure rotation gives no
// parallax. Pairs that do not back-project or re-project are skipped; *count gets the number
// used (0 -> returns 0).
double mean_rotation_compensated_parallax(const CameraModel& model, const Eigen::Matrix3d& R_cur_kf,
                                          const std::vector<Eigen::Vector2f>& uv_kf,
                                          const std::vector<Eigen::Vector2f>& uv_cur, int* count);

}  // namespace geoflow
