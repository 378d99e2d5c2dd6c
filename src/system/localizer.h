// Localization-only mode against a loaded map: relocalize a frame (place query + gPnP
// verification), then track each next frame on the map's local submap (no new keyframes, map
// never modified), relocalizing again when tracking is lost; with the statistics of it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "features/frontend.h"
#include "features/orb/vocabulary.h"
#include "geometry/se3.h"
#include "imu/imu_types.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "map/map.h"
#include "system/relocalizer.h"
#include "system/timing_stats.h"

namespace geoflow {

struct LocalizerOptions {
  RelocalizerOptions relocalization;
  // Keypoints keep this margin from the image edge and the fisheye circle (tracking.border_px).
  int border_px = 8;
  // Tracking on the map: windows of this radius around the predicted projections of the local
  // submap's points; when too few inliers result, once more with wide_search_radius_px.
  double search_radius_px = 15.0;
  double wide_search_radius_px = 30.0;
  // After the first motion-only BA the points are projected again from the refined pose and
  // searched within this radius (ORB-SLAM's track-local-map step).
  double refine_search_radius_px = 5.0;
  double window_ratio = 0.9;          // best / second best inside a window
  double max_view_angle_rad = 60.0 * 3.14159265358979323846 / 180.0;
  // The submap: the reference keyframe and its best covisible keyframes, this many in all.
  int local_keyframes = 20;
  // Fewer motion-BA inliers over all cameras: tracking is lost (tracking.min_tracked_total).
  int min_tracked_inliers = 30;
  // While not localized, a relocalization attempt every this many frames (1 = every frame).
  int relocalize_every = 1;
  // IMU prediction (when the frames carry IMU samples and the map is gravity-aligned, i.e. its
  // keyframes have velocities from an IMU initialisation); otherwise constant velocity.
  bool use_imu = true;
  // With the IMU prediction, motion-only BA also carries the IMU factor from the previous frame,
  // whose state is optimised under the prior the previous BA left (ORB-SLAM3's tracking against
  // the last frame); after a relocalization that prior starts from the sigmas below.
  bool imu_factor = true;
  double relocalized_position_sigma_m = 0.01;
  double relocalized_rotation_sigma_rad = 0.01;
  double relocalized_velocity_sigma_mps = 1.0;
  double relocalized_gyro_bias_sigma = 0.01;    // rad/s
  double relocalized_accel_bias_sigma = 0.1;    // m/s^2
  double gravity_magnitude = kGravityMagnitude;
  BaOptions ba;  // motion-only BA (scale_factor replaced by the frame features' own)
};

// What the localizer did with one frame.
struct LocalizedFrame {
  std::size_t index = 0;
  int64_t t_ns = 0;
  bool has_pose = false;
  SE3 T_w_b;                        // body pose in the map's world frame
  // relocalizing (no pose yet, or lost), relocalized (pose from relocalization on this frame),
  // tracking (pose from tracking on the map).
  std::string status;
  bool relocalization_attempted = false;
  double relocalization_ms = 0.0;   // of the attempt on this frame
  int inliers = 0;                  // map-point inliers of the pose
  std::vector<int> inliers_per_camera;
  KeyFrameId reference = kNoKeyFrame;  // the map keyframe the pose was found at
  bool imu_prediction = false;      // the prediction came from IMU propagation
  bool imu_factor = false;          // motion-only BA carried the IMU factor
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();  // estimated by the IMU BA (else zero)
  double ms = 0.0;                  // the whole process() call (features included)
};

struct LocalizationStats {
  std::size_t frames = 0;
  std::size_t frames_localized = 0;         // with a pose
  std::size_t relocalization_attempts = 0;
  std::size_t relocalization_successes = 0;
  std::size_t tracking_losses = 0;          // tracking -> lost transitions
  // The first success: its frame, the dataset time from the first frame to it (s), and the
  // wall time from the start of the first frame's processing to its end (ms).
  bool relocalized = false;
  std::size_t first_relocalization_frame = 0;
  double first_relocalization_sequence_s = 0.0;
  double first_relocalization_wall_ms = 0.0;
  Series attempt_ms;                        // every relocalization attempt
  Series successful_attempt_ms;
  Series tracking_ms;                       // tracking on the map (prediction to final BA)
  Series frame_ms;                          // process() end to end
  Series inliers;                           // per localized frame
  std::size_t map_keyframes = 0;
  std::size_t map_points = 0;
  std::string retrieval;                    // unified | reference_camera
  double wall_s = 0.0;

  double success_rate() const {
    return relocalization_attempts > 0
               ? static_cast<double>(relocalization_successes) / static_cast<double>(relocalization_attempts)
               : 0.0;
  }
};

// Keys: frames, frames_localized, relocalization_attempts, relocalization_successes,
// relocalization_success_rate, tracking_losses, relocalized, first_relocalization_{frame,
// sequence_s, wall_ms}, relocalization_attempt_ms / relocalization_success_ms / tracking_ms /
// frame_ms / inliers as {count, mean, median, p95, max}, map_keyframes, map_points, retrieval,
// wall_s.
nlohmann::json to_json(const LocalizationStats& stats);
// One line: frames localized, first relocalization, success rate, ms per attempt and frame.
std::string format_localization_summary(const LocalizationStats& stats);

class Localizer {
 public:
  // The map's keyframes must carry place descriptors of `vocabulary` (compute_place_descriptors).
  // map, frontend and vocabulary must outlive the localizer; the rig is the frames' (the map's
  // own, as load_map checked). noise: the IMU's. Throws Error for an empty map or bad options.
  Localizer(const Map& map, const Rig& rig, const FeatureFrontend& frontend, const Vocabulary& vocabulary,
            const LocalizerOptions& options = LocalizerOptions(), const ImuNoise& noise = ImuNoise());
  ~Localizer();
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  // One multi-frame (one 8-bit image per rig camera; IMU samples since the previous frame).
  // Timestamps must increase. Throws Error on a wrong image count.
  LocalizedFrame process(const MultiFrame& frame);
  // The same with features already extracted (one FeatureSet per camera, e.g. by a test);
  // IMU samples from `frame.imu`, its images are not used.
  LocalizedFrame process_features(const MultiFrame& frame, std::vector<FeatureSet> cameras);

  // Every frame with a pose, in the map's world frame (body poses).
  const Trajectory& trajectory() const;
  LocalizationStats stats() const;
  bool localized() const;
  // Whether the map is gravity-aligned with keyframe velocities (IMU prediction possible).
  bool map_is_inertial() const;
  const Relocalizer& relocalizer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace geoflow
