// What a run measured: per-stage time per multi-frame (extraction, stage 1, stage 2, motion BA,
// local BA), tracked features per camera, keyframes, points, tracking losses; as JSON (docs/run.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "loop/closed_loop.h"
#include "loop/vocabulary_adaptation.h"
#include "system/timing_stats.h"

namespace geoflow {

// Stage names, in pipeline order, as they appear in the JSON.
inline const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> names = {"extraction", "flow",         "stage1",   "stage2",
                                                 "motion_ba",  "tracking",     "tracking_cpu", "local_ba",
                                                 "local_mapping", "keyframe_wait", "keyframe_insert", "frame"};
  return names;
}

// Loop closing over a run (all maps).
struct LoopRunStats {
  bool active = false;        // loop closure ran (enabled and a vocabulary loaded)
  std::size_t queries = 0;    // keyframes queried against the place database
  std::size_t detected = 0;   // queries with a consistent candidate
  std::size_t accepted = 0;   // loops verified and corrected
  std::size_t rejected = 0;   // detected but rejected by verification
  Series query_ms;            // per query: descriptors, database, consistency, verification
  Series correction_ms;       // per accepted loop: pose graph, point correction, fusion
  Series global_ba_ms;        // per accepted loop with global BA
  std::vector<ClosedLoop> closed;  // per accepted loop, in order
  std::vector<VocabularyAdaptation> adaptations;  // loop.adapt_vocabulary's retrainings, in order
};

// Relocalization inside a run (after a tracking loss, into a loaded map) and map merges.
struct SessionRunStats {
  bool relocalization_active = false;  // a vocabulary was loaded
  bool loaded_map = false;             // the run continued a saved map
  std::size_t loaded_keyframes = 0;    // keyframes of the loaded map at the start
  std::size_t relocalization_attempts = 0;
  std::size_t relocalization_successes = 0;
  Series relocalization_ms;             // per attempt: extraction, query, verification, database upkeep
  bool relocalized_into_loaded_map = false;
  double first_relocalization_s = -1.0;  // dataset time from the first frame to it (-1: none)
  std::size_t merge_attempts = 0;        // keyframes of a newer map queried against older ones
  std::size_t merges = 0;
  Series merge_query_ms;                 // per merge attempt
  Series merge_ms;                       // per merge: transform, fusion, seam BA
};

struct RunStats {
  std::string mode;                  // sensor mode, e.g. "3-camera-inertial"
  bool deterministic = true;
  std::vector<std::string> camera_names;
  std::size_t frames = 0;            // multi-frames processed
  std::size_t frames_with_pose = 0;  // frames that got a pose estimate (not initializing)
  std::size_t frames_lost = 0;       // frames tracked by IMU coasting only, or with no pose
  std::size_t tracking_losses = 0;   // transitions from tracking to lost
  std::size_t maps = 0;              // maps started (1 + new maps after losses)
  std::size_t keyframes = 0;         // good keyframes in all maps at the end
  std::size_t keyframes_created = 0;  // keyframes ever inserted
  std::size_t points = 0;            // good map points in all maps at the end
  double wall_s = 0.0;               // from the first frame in to the end of finish()
  // Milliseconds for each stage of stage_names(), one value per multi-frame for extraction (ORB
  // detection of new tracks), flow (pyramids and Lucas-Kanade), stage1, stage2, motion_ba and
  // tracking (the whole tracker call, the sum of those five); one value per keyframe for local_ba
  // and local_mapping (the whole keyframe insertion, on the mapping thread in realtime mode);
  // frame is System::process() end to end (in deterministic mode it includes local mapping);
  // keyframe_wait, realtime only, one value per keyframe: how long the tracker waited for local
  // mapping, before handing it over (run.mapping_backlog) and until it was mapped
  // (run.wait_for_local_ba).
  std::map<std::string, Series> stage_ms;
  // tracking_cpu again, split by minute of sensor time since the first frame: whether tracking
  // gets slower as the map grows.
  std::vector<Series> tracking_cpu_per_minute;
  // The tracker's stages the same way (CPU: extraction, flow, stage1, stage2, motion_ba), and
  // the map's good keyframes and points as each minute began: which stage grows with what.
  std::map<std::string, std::vector<Series>> stage_cpu_per_minute;
  std::vector<std::size_t> keyframes_per_minute, points_per_minute;
  // Per camera: tracked features (inlier tracks with and without map points) per frame, and
  // tracked map points per frame.
  std::vector<Series> tracked_features;
  std::vector<Series> tracked_points;
  // Per camera and frame: map-point tracks aligned to their anchor patch, and re-anchored.
  std::vector<Series> anchor_aligned;
  std::vector<Series> anchor_reset;
  std::map<std::string, std::size_t> status_counts;  // frames per tracking status
  std::map<std::string, std::size_t> keyframe_reasons;  // keyframes inserted, by the policy rule that fired
  // Frames whose motion-only BA failed, by how the tracker's re-search ended (TrackingResult::recovery),
  // and frames whose prediction the flow replaced ("repredicted").
  std::map<std::string, std::size_t> tracking_recovery;
  LoopRunStats loop;
  SessionRunStats sessions;

  double frames_per_second() const { return wall_s > 0.0 ? static_cast<double>(frames) / wall_s : 0.0; }
};

// Keys: mode, deterministic, cameras[], frames, frames_with_pose, frames_lost, tracking_losses,
// maps, keyframes, keyframes_created, points, wall_s, frames_per_second,
// stages.<name>.{count,mean_ms,median_ms,p95_ms,max_ms,total_ms} for every stage_names() entry,
// ms_per_frame (= stages.frame), tracked_features[], tracked_points[], anchor_aligned[] and
// anchor_reset[] of
// {camera, mean, median, p95, min, max}, status_counts.<status>, keyframe_reasons.<rule>,
// loop.{active, queries, detected, accepted, rejected} and loop.{query_ms, correction_ms,
// global_ba_ms}.{count,mean_ms,median_ms,p95_ms,max_ms,total_ms}, sessions.{relocalization_active,
// loaded_map, loaded_keyframes, relocalization_attempts, relocalization_successes,
// relocalized_into_loaded_map, first_relocalization_s, merge_attempts, merges} and
// sessions.{relocalization_ms, merge_query_ms, merge_ms}.{count,mean_ms,...}.
nlohmann::json to_json(const RunStats& stats);

// The summary printed at the end of `geoflow run`: frames, keyframes, points, losses, ms/frame.
std::string format_summary(const RunStats& stats);

}  // namespace geoflow
