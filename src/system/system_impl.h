// The System's internal state, shared by system.cpp (the per-frame pipeline) and
// system_sessions.cpp (relocalization after a loss, loaded maps, map merging). Not installed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "features/frontend.h"
#include "features/orb/vocabulary.h"
#include "imu/imu_types.h"
#include "map/map.h"
#include "system/frame_record.h"
#include "system/loop_link.h"
#include "system/mapping_link.h"
#include "system/run_relocalizer.h"
#include "system/system.h"
#include "system/timing_stats.h"
#include "tracking/tracker.h"

namespace geoflow {

// IMU samples kept for the pre-integration from a map's newest keyframe to a relocalized frame.
constexpr int64_t kRecentImuNs = 10'000'000'000;
// A relocalization inlier becomes a link of the tracker's keypoint within this many pixels.
constexpr double kTransferRadiusPx = 2.0;

struct System::Impl {
  SystemConfig config;
  SessionOptions sessions;
  SystemSensors sensors;
  SensorSetup setup;
  std::shared_ptr<const Rig> rig;
  ImuNoise noise;
  bool deterministic = true;
  std::unique_ptr<FeatureFrontend> frontend;
  std::vector<std::unique_ptr<Map>> maps;  // the current one is the last
  std::vector<bool> map_inertial;          // per map: IMU-initialised (gravity-aligned) when left
  std::vector<SE3> maps_to_output;         // each map's world frame in the first map's (as tracked)
  struct MapTie {
    bool tied = false;
    std::size_t record = 0;
    SE3 pose;  // that record's pose in the output frame
  };
  std::vector<MapTie> ties;                // per map: how a map after a loss joins the trajectory
  std::unique_ptr<MappingLink> mapping;
  std::unique_ptr<Tracker> tracker;
  std::unique_ptr<LoopLink> loop;  // null when loop closure is off; destroyed before mapping

  // Relocalization (after a loss, into a loaded map) and map merging: null without a vocabulary.
  std::shared_ptr<const Vocabulary> vocabulary;
  std::unique_ptr<RunRelocalizer> relocalizer;
  std::unique_ptr<RunRelocalizer> merge_finder;  // keyframes of the current map against the one before
  // A new map is deferred (tracker in kNeedsNewMap, or not initialised on a loaded map with the
  // initializer held) while relocalization into the current map is tried.
  bool awaiting_relocalization = false;
  int failed_relocalizations = 0;  // attempts with features that failed while awaiting
  // After a relocalization without a velocity (no IMU coasting state): the tracker runs without
  // the IMU until local mapping has estimated the velocity at the next keyframe.
  bool imu_resume_at_next_keyframe = false;
  ImuSamples recent_imu;
  bool loaded_map = false;
  bool warned_no_relocalization = false;
  int64_t first_t_ns = 0;

  std::vector<FrameRecord> records;
  RunStats stats;
  TrackingState last_state = TrackingState::kNotInitialized;
  bool was_tracking = false;
  // The last frame the tracker tracked: coasting ends max_coast_s after it (docs/run.md).
  bool has_tracked = false;
  int64_t last_tracked_t_ns = 0;
  bool need_map_alignment = false;  // a new map's first pose is to be tied to the last output pose
  SE3 last_output_pose;
  bool has_last_output_pose = false;
  // The last IMU-initialised state in the output frame (gravity -z) and the IMU since, to carry
  // the trajectory across frames without a map after a loss.
  struct Coast {
    bool valid = false;
    int64_t t_ns = 0;
    NavState state;
    ImuBias bias;
    ImuSamples imu;  // samples after t_ns
  } coast;
  // The coasting state at t_ns in the output frame, when the IMU covers the interval.
  bool coast_state_at(int64_t t_ns, NavState* state) const;
  // The output pose at t_ns: the coast state propagated there when possible, else the last pose.
  SE3 output_pose_at(int64_t t_ns) const;
  Stopwatch clock;
  bool started = false;
  bool finished = false;
  std::string last_status = "not_initialized";
  mutable std::size_t shown_keyframes = 0;  // the progress line's last counts
  mutable std::size_t shown_points = 0;

  Map* map() { return maps.back().get(); }
  void start_new_map();
  FrameEstimate process(const MultiFrame& frame);

  // system_sessions.cpp
  // Loads loop.vocabulary (when set), for relocalization, merging and loop closure.
  void load_place_vocabulary();
  // The relocalizers (after the loop link: the direct-index level depends on it).
  void set_up_relocalization();
  // loop.adapt_vocabulary: the loop link's vocabulary, once it swapped one in, becomes the
  // relocalizers' and the one --save-map stores.
  void adopt_loop_vocabulary();
  // The loaded map becomes map 0; the tracker waits for relocalization into it.
  void adopt_loaded_map(std::unique_ptr<Map> loaded);
  // Whether this frame's tracking state calls for a relocalization attempt.
  bool wants_relocalization(TrackingState state) const;
  // Tries to relocalize the tracked frame into the current map; on success the tracker resumes
  // there at the relocalized pose, a keyframe is made of the frame (*keyframe), and *result
  // says kTracking with the frame's new pose and map links.
  bool try_relocalization(TrackingResult* result, KeyFrameId* keyframe);
  // After kNeedsNewMap: defer the new map while relocalization has patience left.
  void on_needs_new_map();
  void remember_imu(const ImuSamples& samples, int64_t t_ns);

  // system_merge.cpp
  // Queries keyframe `keyframe` (made of `frame`, this process() call's frame) of the current
  // map against the map before it; verified, the current map merges into it (merge_into_previous).
  void try_merge(const Frame& frame, KeyFrameId keyframe);
  void merge_into_previous(const RelocalizationAttempt& attempt, KeyFrameId query, const Frame& frame);
};

}  // namespace geoflow
