// Loop closing for new keyframes: vocabulary descriptors, place-database query, consistency
// check, multi-camera verification of the best candidates, loop correction and global BA.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "features/frontend.h"
#include "loop/adapted_vocabulary.h"
#include "loop/closed_loop.h"
#include "loop/loop_fusion.h"
#include "features/orb/vocabulary.h"
#include "loop/loop_consistency.h"
#include "loop/loop_correction.h"
#include "loop/loop_global_ba.h"
#include "loop/loop_verifier.h"
#include "loop/place_database.h"
#include "map/map.h"

namespace geoflow {

struct LoopCloserOptions {
  // Global BA over the whole map needs more than BaOptions' 0.2 s per round (local BA's budget).
  LoopCloserOptions() { global_ba_options.max_solver_time_s = 10.0; }

  PlaceRetrieval retrieval = PlaceRetrieval::kUnified;
  PlaceQueryOptions query;
  // Candidates must be at least this many keyframes older than the query (by id) and
  // query.exclude_recent_ns older in time.
  int min_keyframe_gap = 30;
  int consistency_queries = 3;   // LoopConsistency's required_queries
  int max_verifications = 3;     // consistent candidates verified per query, best first
  // After an accepted loop, this many keyframes are not queried (they see the loop area already).
  int keyframes_after_loop = 10;
  int direct_index_levels_up = kDefaultDirectIndexLevelsUp;  // at most levels - 2 of the vocabulary
  // Whether the map's scale is observable without the IMU (depth or overlapping cameras). False
  // for a monocular camera: loops are then verified with a Sim(3) (verify_keyframe_sim3) and
  // corrected by the 7-DoF graph, except once the map is IMU-initialised (`inertial`).
  bool metric_scale = true;
  LoopVerifierOptions verifier;
  LoopCorrectionOptions correction;  // four_dof and seven_dof are set per call
  // After the correction, the old neighbourhood's points are fused into the query's one, so
  // that global BA sees the loop through shared points and not through the verifier's few.
  bool fuse_neighbourhoods = true;
  LoopFusionOptions fusion;
  bool global_ba = true;
  BaOptions global_ba_options;
  // A map of more keyframes than this gets a BA of the loop's welded area instead of the whole
  // map (ORB-SLAM3 runs its global BA after a loop only below 200 keyframes for the same
  // reason: a whole-map BA grows with the map, 12-42 s at 400 keyframes here, and a robot that
  // circles a room closes a loop every few seconds). The window: the query's and the candidate's
  // best covisible keyframes (window_keyframes_per_side each, themselves included) free, at most
  // window_max_fixed_keyframes other observers of their points fixed. 0: always the whole map.
  int global_ba_max_keyframes = 200;
  int window_keyframes_per_side = 20;
  int window_max_fixed_keyframes = 20;
  // process_keyframe leaves the global BA to run_pending_global_ba(), for a caller that runs
  // it beside local mapping (realtime: the mapper must not stand still for seconds, nor the
  // tracker waiting to hand it keyframes; ORB-SLAM3 runs its global BA on its own thread too).
  bool defer_global_ba = false;
  // loop.adapt_vocabulary: retrain the vocabulary on the map's own keyframes at doubling
  // keyframe counts (adaptation.min_keyframes, twice that, ...) and swap it in
  // (docs/vocabulary.md).
  bool adapt_vocabulary = false;
  VocabularyAdaptationOptions adaptation;
};


// One query of LoopCloser::process_keyframe.
struct LoopQueryResult {
  KeyFrameId query = kNoKeyFrame;
  bool queried = false;        // false: no map, skipped after a loop, or no descriptor
  int candidates = 0;          // from the place database
  int consistent = 0;          // passed the consistency check (a loop "detected" when > 0)
  int verified = 0;            // verifications run
  bool accepted = false;       // one verification passed and the loop was corrected
  LoopVerification verification;  // the accepted one, else the last one run
  LoopCorrectionReport correction;
  LoopFusionReport fusion;     // the neighbourhoods' points fused after the correction
  MapGlobalBaReport global_ba;
  bool global_ba_pending = false;  // defer_global_ba: run_pending_global_ba() does it
  int global_ba_window = 0;        // keyframes free in a window BA (global_ba_max_keyframes); 0: whole map
  double query_ms = 0.0;       // descriptors, database, consistency and verification
  double correction_ms = 0.0;  // correct_loop
  double global_ba_ms = 0.0;
};

struct LoopClosingStats {
  int64_t queries = 0;
  int64_t detected = 0;  // queries with a consistent candidate
  int64_t accepted = 0;  // loops corrected
  int64_t rejected = 0;  // detected, but no candidate passed verification
  std::vector<double> query_ms;       // one per query
  std::vector<double> correction_ms;  // one per accepted loop
  std::vector<double> global_ba_ms;   // one per accepted loop with global BA
  std::vector<KeyFrameId> loop_queries;      // accepted loops: query keyframe ...
  std::vector<KeyFrameId> loop_candidates;  // ... and the old keyframe it closed on
  // The same loops by time, with inliers, correction and relative pose.
  std::vector<ClosedLoop> closed;
  std::vector<VocabularyAdaptation> adaptations;  // loop.adapt_vocabulary's retrainings
};

class LoopCloser {
 public:
  // map, vocabulary, frontend and rig must outlive the closer. Throws Error for null map or
  // rig, an empty vocabulary or options out of range.
  LoopCloser(Map* map, std::shared_ptr<const Vocabulary> vocabulary, const FeatureFrontend& frontend,
             std::shared_ptr<const Rig> rig, const LoopCloserOptions& options = LoopCloserOptions());

  // Loop closing for keyframe `id` of the map (after its local mapping): computes its
  // descriptors, queries the database, checks consistency, verifies the best candidates and,
  // on acceptance, corrects the loop (4-DoF pose graph when `inertial`, else 6-DoF, or Sim(3)
  // verification and 7-DoF when !metric_scale) and runs global BA (with the IMU when
  // `inertial`); then adds the keyframe to the database. Locks the map's update mutex for each
  // step that reads or writes it. Unknown or bad ids: not queried. `correction_guard`, when
  // given, runs the correction (pose graph, fusion, a global BA that is not deferred): a caller
  // whose local mapping runs beside pauses it there only, not for the query and verification,
  // which read the map under its lock.
  LoopQueryResult process_keyframe(KeyFrameId id, bool inertial,
                                   const WriteBackGuard& correction_guard = WriteBackGuard());

  // With options.defer_global_ba, after process_keyframe accepted a loop: the global BA of the
  // map (with the IMU when the loop was `inertial`), its write-back run through `guard`
  // (global_bundle_adjust_map). No-op when none is pending. Returns the report.
  MapGlobalBaReport run_pending_global_ba(const WriteBackGuard& guard = WriteBackGuard());
  bool global_ba_pending() const { return pending_global_ba_.has_value(); }

  // Continues in another (new) map: database and consistency state are cleared.
  void switch_map(Map* map);

  // With options.adapt_vocabulary, once the map holds the next retraining count of good
  // keyframes (or more: culling can skip the exact count): copies their descriptors under the
  // map's mutex, trains a vocabulary on them without it (seeded: the same keyframes give the
  // same tree), then, under the mutex again, recomputes every good keyframe's place descriptors
  // with it, re-indexes the database and resets the consistency state. Call it on the thread
  // that calls process_keyframe. Returns whether it swapped the vocabulary. `force`: retrain
  // now if the map has more good keyframes than the last training saw (before --save-map).
  bool adapt_vocabulary_if_due(bool force = false);

  // The vocabulary in use (the adapted one after a swap).
  std::shared_ptr<const Vocabulary> vocabulary() const { return vocabulary_; }
  // The direct-index level the keyframes' descriptors are computed at (depends on the depth).
  int direct_index_levels_up() const { return levels_up_; }

  const LoopClosingStats& stats() const { return stats_; }
  const LoopCloserOptions& options() const { return options_; }
  const PlaceDatabase& database() const { return database_; }

 private:
  // The direct-index level for a vocabulary of its depth (options.direct_index_levels_up, clamped).
  int direct_index_levels_up_for(const Vocabulary& vocabulary) const;
  // What the BA after a loop adjusts: the whole map (empty window) or the loop's welded area.
  struct LoopBa {
    bool inertial = false;
    std::vector<KeyFrameId> window;
  };
  // The BA after the loop of query and candidate, chosen by the map's size. Call under the lock.
  LoopBa plan_loop_ba(KeyFrameId query, KeyFrameId candidate, bool inertial) const;
  // That BA (write-back through guard when given), its time added to the stats.
  MapGlobalBaReport global_ba(const LoopBa& ba, const WriteBackGuard& guard = WriteBackGuard());

  Map* map_;
  std::shared_ptr<const Vocabulary> vocabulary_;
  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend& frontend_;
  LoopCloserOptions options_;
  int levels_up_;
  LoopVerifier verifier_;
  PlaceDatabase database_;
  LoopConsistency consistency_;
  KeyFrameId last_loop_keyframe_ = kNoKeyFrame;
  std::optional<LoopBa> pending_global_ba_;  // deferred BA after a loop
  std::size_t next_adaptation_ = 0;  // good keyframes at which the next retraining is due
  LoopClosingStats stats_;
};

}  // namespace geoflow
