#include "tracking/keyframe_policy.h"

#include <algorithm>

#include "common/error.h"

namespace geoflow {

const char* keyframe_reason_name(KeyframeReason reason) {
  switch (reason) {
    case KeyframeReason::kNone:
      return "none";
    case KeyframeReason::kParallax:
      return "parallax";
    case KeyframeReason::kTrackedRatio:
      return "tracked-ratio";
    case KeyframeReason::kInterval:
      return "interval";
    case KeyframeReason::kCameraLost:
      return "camera-lost";
  }
  return "unknown";
}

KeyframeDecision decide_keyframe(const KeyframePolicyInput& in, const KeyframePolicyOptions& o) {
  KeyframeDecision d;
  const bool weak = in.tracked_map_points < o.weak_tracking_inliers;
  if (in.frames_since_keyframe < o.min_frames_between && !weak) return d;
  auto fire = [&](KeyframeReason r) {
    d.make = true;
    d.reason = r;
    return d;
  };
  if (in.seconds_since_keyframe >= o.max_interval_s) return fire(KeyframeReason::kInterval);
  if (in.reference_map_points > 0 &&
      in.tracked_map_points < o.min_tracked_ratio * in.reference_map_points) {
    return fire(KeyframeReason::kTrackedRatio);
  }
  const std::size_t n =
      std::min(in.camera_tracks_at_keyframe.size(), in.camera_tracks_surviving.size());
  for (std::size_t k = 0; k < n; ++k) {
    const int had = in.camera_tracks_at_keyframe[k];
    if (had >= o.min_camera_tracks && in.camera_tracks_surviving[k] < o.camera_lost_ratio * had) {
      return fire(KeyframeReason::kCameraLost);
    }
  }
  if (in.mean_parallax_px > o.parallax_px) return fire(KeyframeReason::kParallax);
  return d;
}

double mean_rotation_compensated_parallax(const CameraModel& model, const Eigen::Matrix3d& R_cur_kf,
                                          const std::vector<Eigen::Vector2f>& uv_kf,
                                          const std::vector<Eigen::Vector2f>& uv_cur, int* count) {
  if (uv_kf.size() != uv_cur.size()) throw Error("parallax: pixel lists differ in length");
  double sum = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < uv_kf.size(); ++i) {
    Eigen::Vector3d f;
    Eigen::Vector2d uv;
    if (!model.unproject(uv_kf[i].cast<double>(), &f) || !model.project(R_cur_kf * f, &uv))
      continue;
    sum += (uv - uv_cur[i].cast<double>()).norm();
    ++used;
  }
  if (count != nullptr) *count = used;
  return used > 0 ? sum / used : 0.0;
}

}  // namespace geoflow
