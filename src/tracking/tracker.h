// The multi-camera tracker: per multi-frame, IMU (or constant-velocity) prediction, Stage 1
// (pose-guided flow refined against each track's anchor patch, descriptor re-attachment,
// cross-view check), motion-only BA, Stage 2 (2D-2D check per camera), keyframe decision, and
// the state machine around them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "backend/multi_camera_pnp.h"
#include "camera/rig.h"
#include "features/frontend.h"
#include "imu/preintegration.h"
#include "io/dataset_reader.h"
#include "map/frame.h"
#include "map/map.h"
#include "tracking/feature_tracker.h"
#include "tracking/keyframe_policy.h"
#include "tracking/local_map.h"
#include "tracking/tracker_initializer.h"
#include "tracking/tracking_options.h"

namespace geoflow {

struct TrackerCameraWork;  // tracker_work.h (internal)
struct TrackerFrameContext;

// kNotInitialized: features are tracked and frames go to the initializer.
// kTracking: the pose comes from map points (motion-only BA).
// kLost: too few map-point inliers; the pose coasts on the IMU (or constant velocity) for up to
//        max_coast_s while Stage 1 keeps trying to re-attach the map.
// kNeedsNewMap: coasting ran out; the owner must call start_new_map() (no reset loop).
enum class TrackingState { kNotInitialized, kTracking, kLost, kNeedsNewMap };
const char* tracking_state_name(TrackingState state);

// Milliseconds of one process() call by stage: wall time, and the CPU time of the calling
// thread (the per-camera worker threads and OpenCV's pool are not in it; with threads = 1 and
// cv::setNumThreads(1) it is all the work, whatever the machine's load).
struct StageTimes {
  double flow_ms = 0.0;        // pyramids and Lucas-Kanade (all cameras)
  double extraction_ms = 0.0;  // feature detection for new tracks
  double stage1_ms =
      0.0;  // prediction, map snapshot, guided seeds and checks, re-attachment, cross-view
  double stage2_ms = 0.0;  // 2D-2D RANSAC per camera
  double motion_ba_ms = 0.0;
  double recovery_ms = 0.0;  // re-search of the local map after a failed motion-only BA
  double total_ms = 0.0;
};

struct TrackingTimings : StageTimes {
  StageTimes cpu;  // calling-thread CPU time of the same stages
};

struct CameraTrackingStats {
  int tracks = 0;             // keypoints in the output frame
  int map_points = 0;         // of those, linked to a map point (motion-BA inliers)
  int flowed = 0;             // tracks continued by flow from the previous frame
  int detected = 0;           // new tracks from detection
  int reattached = 0;         // local-map points re-attached by descriptor search
  int stage1_rejected = 0;    // guided flow ended outside the search radius
  int epipolar_rejected = 0;  // cross-view check
  int ba_outliers = 0;
  int stage2_outliers = 0;  // tracks cut by the 2D-2D check
  int anchor_aligned = 0;   // map-point tracks refined against their anchor patch
  int anchor_reset = 0;     // ... re-anchored instead (scale out of range, failed alignment)
  int recovered = 0;        // map points found again by the recovery search
  bool ran_detection = false;
  bool lost = false;  // fewer than min_tracked_per_camera tracks
};

// The output frame, per camera: flowed tracks first (in the previous frame's order, minus the
// lost ones), then re-attached map points, then new detections. point_ids are the map-point
// links that passed Stage 1 and motion-only BA (rejected links are kNoMapPoint: the track goes
// on as a 2D track). inlier is false only for 2D tracks no geometric check could verify (too
// few tracks in that camera for Stage 2); Stage 2 outliers are cut, not returned. Keypoints
// keep the octave they were detected on. Before initialisation T_w_b has the gyro rotation and
// no translation; while lost it is the IMU (or constant-velocity) coasting estimate.
struct TrackingResult {
  TrackingState state = TrackingState::kNotInitialized;
  Frame frame;                // this frame: state, tracks, map links, imu_from_keyframe
  KeyframeDecision keyframe;  // make a keyframe from `frame`
  TrackingTimings timings;
  std::vector<CameraTrackingStats> cameras;
  int map_inliers = 0;           // map-point observations kept by motion-only BA
  int motion_ba_iterations = 0;  // solver iterations over all rounds
  bool used_imu = false;         // IMU propagation and the IMU factor were used
  bool initialized_now = false;  // the initializer succeeded on this frame
  // The flowed map-point tracks disagreed with the prediction: the prediction was replaced by
  // their own PnP pose before the bounded search.
  bool repredicted = false;
  // Motion-only BA failed and the local map was searched again: "" (not needed), "projection"
  // (in a window grown by the motion), "descriptors" (without a pose prior), "failed".
  std::string recovery;
};

class Tracker {
 public:
  // rig: copied; frontend and map (and initializer, may be null) must outlive the tracker.
  // noise: the IMU noise model used for pre-integration.
  Tracker(const Rig& rig, const FeatureFrontend& frontend, const TrackingOptions& options,
          const ImuNoise& noise, Map* map, TrackerInitializer* initializer = nullptr);

  // Tracks one multi-frame (one 8-bit image per rig camera, of the calibrated size; colour is
  // converted). Timestamps must increase. Throws Error on malformed input.
  TrackingResult process(const MultiFrame& input);

  // Starts tracking from a state set by the caller: `frame` must be the frame the last
  // process() returned (same index and track ids), now carrying its pose, velocity, bias,
  // reference keyframe and point_ids; the map holds that keyframe and the points.
  void initialize_from(const Frame& frame, bool imu_initialized);

  // After the mapper's IMU initialisation (gravity-aligned metric map with velocities and
  // biases): the next frame is predicted from the newest keyframe's state with the IMU.
  void set_imu_initialized(bool initialized);
  bool imu_initialized() const { return imu_initialized_; }

  // Continue in a fresh (empty) map: back to kNotInitialized; feature tracks are kept, their
  // map links dropped; the initializer is reset.
  void start_new_map(Map* map);
  // Forget everything (tracks, state, map links); the next frame is a first frame.
  void reset();

  TrackingState state() const { return state_; }
  const TrackingOptions& options() const { return options_; }

 private:
  struct ReferenceInfo {
    KeyFrameId id = kNoKeyFrame;
    int64_t t_ns = 0;
    SE3 T_w_b;
    Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
    ImuBias bias;
    int map_points = 0;
    std::vector<std::unordered_map<int64_t, Eigen::Vector2f>> track_uv;  // per camera
    std::vector<int> camera_tracks;
  };

  // Where a track's anchor patch is (tracker_anchors.cpp): the image it was anchored in, its
  // pixel there and the camera pose then (in the current world frame).
  struct TrackAnchor {
    cv::Mat image;
    Eigen::Vector2f uv = Eigen::Vector2f::Zero();
    SE3 T_w_c;
    bool pose_known = false;  // false before there was a map: re-anchored at first use
  };

  // Runs fn(k) for every camera, on options_.threads threads (1 = inline).
  void for_each_camera(const std::function<void(std::size_t)>& fn) const;
  std::vector<cv::Mat> gray_images(const MultiFrame& input) const;
  void append_imu(const ImuSamples& samples);
  void trim_imu_buffer(int64_t keep_from_ns);
  bool imu_covers(int64_t t0, int64_t t1) const;
  // Reads the map under its lock: the reference (newest) keyframe, map links of recent
  // keyframes for the tracks, the local map. When the reference keyframe is new or its state
  // moved, re-anchors the last frame on it and returns true.
  bool sync_with_map(LocalMap* local);
  void rebuild_imu_from_keyframe();
  void extend_imu_from_keyframe(int64_t t_now_ns);
  void adopt_state(const Frame& frame, bool imu_initialized);
  // The steps of process() (tracker_stages.cpp).
  void predict(const MultiFrame& input, TrackerFrameContext* ctx);
  void run_motion_ba(const MultiFrame& input, TrackerFrameContext* ctx,
                     std::vector<TrackerCameraWork>* work, TrackingResult* result);
  void run_stage2(const MultiFrame& input, const TrackerFrameContext& ctx,
                  std::vector<TrackerCameraWork>* work, TrackingResult* result) const;
  KeyframeDecision keyframe_decision(const Frame& frame, int map_inliers) const;
  // Multi-camera PnP + RANSAC at the motion-BA inlier threshold; success needs
  // min_tracked_total inliers and this share of the correspondences (tracker_recovery.cpp).
  MultiCameraPnpResult solve_pnp(const std::vector<PnpCorrespondence>& correspondences,
                                 double min_inlier_ratio, uint64_t seed) const;
  // When most flowed map-point tracks end outside the search radius of their predicted
  // projections, the prediction (a constant-velocity guess after a sudden turn, the zero motion
  // of a new map) is wrong rather than the flow: their PnP pose becomes the prediction and the
  // guided projections are recomputed. True when it replaced the prediction.
  bool repredict_from_flow(TrackerFrameContext* ctx, std::vector<TrackerCameraWork>* work,
                           uint64_t seed) const;
  // After a failed motion-only BA, before the frame is lost (ORB-SLAM's motion-model search,
  // then its reference-keyframe search): full detections are matched to the local map by
  // projection at the prediction in a window grown by the predicted image motion, else by
  // descriptor alone; a PnP pose from those matches seeds a guided search in the normal
  // window, whose matches replace the frame's map links, and motion-only BA runs again.
  bool recover_tracking(const MultiFrame& input, TrackerFrameContext* ctx,
                        std::vector<TrackerCameraWork>* work, TrackingResult* result);
  // Aligns the flowed map-point tracks to their anchors at the predicted pose, and marks the
  // tracks to re-anchor (tracker_anchors.cpp).
  void refine_against_anchors(const TrackerFrameContext& ctx, std::vector<TrackerCameraWork>* work,
                              TrackingResult* result) const;
  // Anchors of the output frame's tracks: kept, new for new tracks, or re-anchored here.
  void update_anchors(const Frame& frame, bool pose_known,
                      const std::vector<TrackerCameraWork>& work);
  // Anchor poses no longer apply (another world frame): each track re-anchors at its next use.
  void forget_anchor_poses();
  // Rotation of camera k from body pose b to body pose a: p_ca = R p_cb (+ t).
  Eigen::Matrix3d camera_rotation(std::size_t k, const SE3& T_w_a, const SE3& T_w_b) const;
  // A keypoint's depth where camera k's depth image measures one surface there, else 0;
  // R_depth_image from depth_rotations().
  float depth_at(const cv::Mat& depth, std::size_t k, const Eigen::Matrix3d& R_depth_image,
                 const Eigen::Vector2f& uv) const;
  // Each camera's rotation from the image's time to its depth image's (FrameCamera::R_depth_image)
  // at body pose T_w_b, from the turn since the last frame; identities without depth or history.
  std::vector<Eigen::Matrix3d> depth_rotations(const MultiFrame& input, const SE3& T_w_b) const;

  Rig rig_;
  const FeatureFrontend& frontend_;
  TrackingOptions options_;
  ImuNoise noise_;
  Map* map_;
  TrackerInitializer* initializer_;
  std::vector<FeatureTracker> trackers_;

  TrackingState state_ = TrackingState::kNotInitialized;
  bool imu_initialized_ = false;
  bool imu_just_initialized_ = false;
  bool has_last_ = false;
  Frame last_;
  std::optional<std::pair<int64_t, SE3>> before_last_;  // for the constant-velocity model
  std::vector<std::pair<int64_t, SE3>> pose_history_;  // recent frames, to re-anchor on map changes
  std::optional<Eigen::MatrixXd> last_information_;    // 15x15 of the last IMU motion BA
  ImuSamples imu_buffer_;
  ReferenceInfo reference_;
  std::optional<PreintegratedImu> imu_from_keyframe_;  // reference keyframe -> last frame
  int64_t imu_from_keyframe_end_ns_ = 0;
  int frames_since_keyframe_ = 0;
  int64_t last_keyframe_request_ns_ = 0;
  int64_t lost_since_ns_ = 0;
  int64_t next_track_id_ = 0;
  // Track id -> the map point whose link to it was rejected: that link is not re-adopted from
  // the keyframes (another point, e.g. a new triangulation, may be).
  std::unordered_map<int64_t, MapPointId> dropped_links_;
  std::vector<std::unordered_map<int64_t, TrackAnchor>> anchors_;  // per camera, by track id
  float scale_factor_ = 1.2f;
};

}  // namespace geoflow
