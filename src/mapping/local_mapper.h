// Local mapping: inserts keyframes made from tracked frames, triangulates new points, runs the
// visual-inertial initialisation and local VI-BA, and culls points and redundant keyframes.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "features/frontend.h"
#include "imu/imu_initialization.h"
#include "map/frame.h"
#include "map/map.h"
#include "mapping/keyframe_builder.h"
#include "mapping/neighbour_fusion.h"
#include "mapping/triangulator.h"

namespace geoflow {

struct LocalMapperOptions {
  LocalMapperOptions() {
    // A loose linear scale (> 5 % relative std) is retried with more keyframes rather than
    // accepted: a wrong start is not recovered from by the local VI-BA.
    imu_init.max_scale_relative_std = 0.05;
  }

  // Realtime: keyframes are processed on the mapper's own thread from a queue. Deterministic
  // (false): insert_keyframe processes the keyframe before it returns.
  bool realtime = false;

  int local_window_size = 10;       // keyframes optimised by local BA (the local keyframes)
  int triangulation_keyframes = 10;  // keyframes searched for the new keyframe's tracks

  bool local_ba = true;
  // Keyframes outside the window that see its points enter local BA fixed, at most this many
  // (those with the most such observations).
  int max_fixed_keyframes = 10;
  BaOptions ba;                     // ba.max_iterations = config local_ba_iterations

  // Metric map (the initializer's InitializationResult::metric: overlapping cameras or depth):
  // points need 3 observations rather than 2 to survive, cross-camera triangulation runs (in
  // an up-to-scale map its metric points would not fit), and the IMU initialisation keeps the
  // scale. Unset: decided from the rig overlap and whether keyframes carry depth. A map made
  // metric by the IMU initialisation counts as metric from then on.
  std::optional<bool> metric;

  // Recent-point culling (ORB-SLAM): a point is culled when its found ratio drops below
  // min_found_ratio, or when recent_point_keyframes keyframes after its creation it has fewer
  // than 2 (non-metric) / 3 (metric) observations; after recent_point_keyframes + 1 it is safe.
  double min_found_ratio = 0.25;
  int recent_point_keyframes = 2;

  // Redundant keyframes: redundant_keyframe_ratio of its point observations are seen by at
  // least redundant_min_observers other keyframes at the same or a finer scale. Never the
  // first, a fixed one, or one of the newest protected_newest_keyframes; with the IMU only when
  // the merged pre-integration spans less than max_imu_keyframe_gap_s.
  bool cull_keyframes = true;
  double redundant_keyframe_ratio = 0.9;
  int redundant_min_observers = 3;
  int protected_newest_keyframes = 2;
  double max_imu_keyframe_gap_s = 0.5;
  // Monocular-inertial maps keep every keyframe until the IMU has given the scale and the first
  // cull_after_refinements refinements ran: culling the slow start's redundant keyframes (merging
  // their short pre-integrations) left the scale 6 % off on the 20 s room-mono test, 1.3 % without;
  // on the 60 s run, culling after all refinements gave 4.5 cm ATE 7-DoF, after two 4.9 cm.
  std::size_t cull_after_refinements = 8;

  // Visual-inertial initialisation (scale for non-metric maps, gravity, velocities, biases):
  // once the keyframes span imu_init_min_duration_s with at least imu_init_min_keyframes.
  // Then the map is rotated (and scaled) so gravity is -z and a full VI-BA runs. Non-metric
  // maps refine scale and gravity again when the map spans each of imu_refine_at_s.
  bool use_imu = true;
  double imu_init_min_duration_s = 2.0;
  int imu_init_min_keyframes = 10;
  int imu_init_max_keyframes = 40;     // newest keyframes used by one initialisation attempt
  // ORB-SLAM3's schedule: 5 and 15 s for every map the IMU scaled, then, for a single camera
  // without depth only (its monocular scale refinement), every 10 s up to 75 s: on the 60 s
  // room-mono run the scale error went from 2.1 % to 0.6 %. A rig started from motion stops after
  // the first two and leaves its scale to local VI-BA with its cross-camera points; that holds it
  // only weakly (corridor-loop-rig3 with the former 11 px flow window: straights 3-6 % long), but
  // all eight refinements were worse there (0.87 m ATE against 0.45 m: each re-scales the whole
  // map to one compromise factor).
  std::vector<double> imu_refine_at_s = {5.0, 15.0, 25.0, 35.0, 45.0, 55.0, 65.0, 75.0};
  std::size_t imu_refinements_for_rigs = 2;
  VisualInertialInitOptions imu_init;  // T_b_c and fix_scale are set by the mapper
  double imu_refine_bias_prior_sigma = 0.01;  // around the current biases, both sensors
  int global_ba_iterations = 20;       // the full VI-BA after (re-)initialisation

  TriangulatorOptions triangulation;
  // After triangulation: the new keyframe's points and its neighbours' fused where they are the
  // same surface point (a revisit and the points of other tracks would otherwise stay twice).
  NeighbourFusionOptions fusion;
  KeyFrameBuilderOptions builder;
};

// How the IMU initialisation moved the map: new = s * R * old for camera-0 centres and points
// (body positions follow through the metric lever arm), R on rotations and velocities.
struct ImuInitializationEvent {
  int generation = 0;               // 1 for the first initialisation, +1 per refinement
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  ImuBias bias;
  SE3 T_b_c0;                       // the lever arm used for body positions
  KeyFrameId newest_keyframe = kNoKeyFrame;  // at the time of the initialisation
  // A body pose of the old map frame in the new one.
  SE3 transform_pose(const SE3& T_w_b_old) const;
  Eigen::Vector3d transform_velocity(const Eigen::Vector3d& v_old) const { return scale * (R * v_old); }
};

// A body pose relative to another body pose (T_a_b) after the map is scaled by `scale`: the
// camera-0 frames keep their relative rotation and their translation scales (body positions
// follow through the lever arm T_b_c0), as ImuInitializationEvent::transform_pose moves them.
SE3 scale_relative_body_pose(const SE3& T_a_b, double scale, const SE3& T_b_c0);

struct LocalMappingStats {
  int64_t keyframes_inserted = 0;
  int64_t keyframes_processed = 0;
  double last_local_ba_ms = 0.0;    // wall time of the last local BA solve
  double total_local_ba_ms = 0.0;
  double last_process_ms = 0.0;     // the whole processing of the last keyframe
  BaReport last_ba;
  TriangulationStats last_triangulation;
  int last_new_points = 0;
  int last_removed_observations = 0;  // BA outliers unlinked
  int last_culled_points = 0;
  int last_culled_keyframes = 0;
  NeighbourFusionReport last_fusion;
  int64_t total_new_points = 0;
  int64_t total_fused_points = 0;         // pairs made one by neighbour fusion
  int64_t total_fusion_observations = 0;  // keypoints that took a neighbour's point
  int64_t total_culled_points = 0;
  int64_t total_culled_keyframes = 0;
  bool imu_initialized = false;
  int imu_generation = 0;
  std::string last_imu_init_message;  // why the last attempt failed, or "ok"
};

class LocalMapper {
 public:
  // map and the frontend (may be nullptr) must outlive the mapper. Throws Error for a null map
  // or rig.
  LocalMapper(Map* map, std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
              const LocalMapperOptions& options = LocalMapperOptions());
  // Finishes the queued keyframes, then stops the thread.
  ~LocalMapper();
  LocalMapper(const LocalMapper&) = delete;
  LocalMapper& operator=(const LocalMapper&) = delete;

  // Makes a keyframe of the frame (KeyFrameBuilder) and adds it to the map at once, so its id
  // is valid on return; then processes it (deterministic) or queues it (realtime). The frame's
  // pre-integration must start at the newest keyframe's time (Error otherwise).
  KeyFrameId insert_keyframe(const Frame& frame);
  // Queues (or processes) a keyframe already in the map, e.g. the initializer's.
  void process_keyframe(KeyFrameId id);

  // Blocks until the queue is empty and nothing is being processed (no-op when deterministic).
  void wait_until_idle();
  // Blocks while `limit` or more keyframes are queued or being processed (limit >= 1; no-op
  // when deterministic or after stop()): a recording can wait for its mapper, so the tracker
  // never runs ahead on a map whose keyframes are not mapped yet. Returns the milliseconds waited.
  double wait_until_pending_below(std::size_t limit);
  // Blocks until local mapping is done with keyframe `id`: triangulation, IMU initialisation,
  // local BA and culling (or it was dropped from the queue, or its processing failed; no-op
  // when deterministic, after stop() and for an id never queued), so the tracker goes on from
  // the map deterministic mode would give it. Returns the milliseconds waited.
  double wait_until_mapped(KeyFrameId id);
  // Stops the thread after the queue is done; later keyframes are processed inline.
  void stop();
  std::size_t queue_size() const;

  // Whether the map is gravity-aligned with IMU states (velocities, biases) estimated.
  bool imu_initialized() const;
  // Declares the map already IMU-initialised (gravity -z, metric, states set), e.g. a map
  // built on ground truth or loaded from disk; it is never re-aligned.
  void set_imu_initialized(bool initialized);
  int imu_generation() const;
  std::optional<ImuInitializationEvent> last_imu_initialization() const;

  LocalMappingStats stats() const;
  bool metric() const { return metric_.load(); }
  const Triangulator& triangulator() const { return triangulator_; }
  const KeyFrameBuilder& builder() const { return builder_; }
  const LocalMapperOptions& options() const { return options_; }

 private:
  void worker();
  void process(KeyFrameId id);
  int triangulate(KeyFrameId id, const std::vector<cv::Mat>& images, TriangulationStats* stats);
  int cull_recent_points();
  void run_local_ba(KeyFrameId id, LocalMappingStats* stats);
  int cull_keyframes(KeyFrameId id);
  // How many of imu_refine_at_s apply to this map (all for a single camera without depth).
  std::size_t imu_refinements_planned() const;
  void try_imu_initialization();
  BaReport run_ba(const std::vector<KeyFrameId>& window, bool global, int iterations,
                  int* removed_observations, double* solve_ms);
  void rethrow_worker_error();
  void mark_mapped(KeyFrameId id);

  Map* map_;
  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend* frontend_;
  LocalMapperOptions options_;
  KeyFrameBuilder builder_;
  Triangulator triangulator_;
  std::atomic<bool> metric_{false};
  bool scale_from_imu_ = false;  // the first IMU initialisation estimated the scale

  // Points created recently: (id, keyframes_processed when created).
  std::vector<std::pair<MapPointId, int64_t>> recent_points_;
  int64_t processed_count_ = 0;  // keyframes processed (the processing thread's clock)

  mutable std::mutex state_mutex_;  // stats_, imu state, queue
  std::condition_variable queue_cv_, idle_cv_;
  std::deque<KeyFrameId> queue_;
  // The images of inserted keyframes until they are processed (sub-pixel cross-camera
  // matches); cv::Mat shares the frame's pixels.
  std::unordered_map<KeyFrameId, std::vector<cv::Mat>> pending_images_;
  bool busy_ = false;
  bool stopping_ = false;
  // The newest keyframe whose processing is over (processing is in id order).
  KeyFrameId mapped_up_to_ = kNoKeyFrame;
  KeyFrameId queued_up_to_ = kNoKeyFrame;  // the newest keyframe queued for the thread
  std::thread thread_;
  LocalMappingStats stats_;
  bool imu_initialized_ = false;
  int imu_generation_ = 0;
  std::size_t imu_refinements_done_ = 0;
  std::size_t imu_init_attempt_keyframes_ = 0;
  std::optional<ImuInitializationEvent> last_imu_event_;
  std::exception_ptr worker_error_;  // a failure on the thread, rethrown to the caller
};

}  // namespace geoflow
