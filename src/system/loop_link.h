// The system's side of loop closing: loads the vocabulary, builds the LoopCloser from the
// configuration and feeds it each keyframe after local mapping (inline, or on its own thread).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "camera/rig.h"
#include "features/frontend.h"
#include "io/config.h"
#include "loop/loop_closer.h"
#include "map/map.h"
#include "system/mapping_link.h"
#include "system/sensor_setup.h"

namespace geoflow {

// The closer options the configuration means (verifier, RANSAC, consistency, gaps, global BA).
LoopCloserOptions loop_closer_options(const SystemConfig& config, const SensorSetup& setup, const Rig& rig,
                                      bool deterministic);

class LoopLink {
 public:
  // Null when loop closure is off: loop.enabled false, or no vocabulary (a warning says so).
  // Throws InputError for a vocabulary file that cannot be read. rig, frontend, map and
  // mapping must outlive the link. `vocabulary`: one already loaded (loop.vocabulary, or the one
  // a loaded map carries); null: load loop.vocabulary.
  static std::unique_ptr<LoopLink> create(const SystemConfig& config, const SensorSetup& setup, bool deterministic,
                                          std::shared_ptr<const Rig> rig, const FeatureFrontend& frontend, Map* map,
                                          MappingLink* mapping,
                                          std::shared_ptr<const Vocabulary> vocabulary = nullptr);
  ~LoopLink();
  LoopLink(const LoopLink&) = delete;
  LoopLink& operator=(const LoopLink&) = delete;

  // A keyframe went to local mapping. Deterministic: it is processed now (call after the
  // mapper processed it); realtime: queued for the loop thread, which pauses local mapping
  // while it queries and corrects.
  void on_keyframe(KeyFrameId id);
  // Blocks until the queue is empty and nothing is being processed.
  void wait_until_idle();
  // Continues in a new map (call wait_until_idle first, before the mapping link switches).
  void switch_map(Map* map);
  // Finishes the queue and stops the thread (idempotent); later keyframes are processed inline.
  void stop();

  LoopClosingStats stats() const;
  // The vocabulary loop closing uses now (loop.adapt_vocabulary swaps it).
  std::shared_ptr<const Vocabulary> vocabulary() const;
  // loop.adapt_vocabulary: retrains now on the map's keyframes when it has more than the last
  // training saw (before --save-map). Call after stop(): the closer is then used by no thread.
  void adapt_now();

 private:
  LoopLink(std::unique_ptr<LoopCloser> closer, MappingLink* mapping, bool realtime);
  // Runs a loop-closer step on the closer's thread; an Error skips it with a warning naming
  // `what`. Either way the stats and vocabulary copies are refreshed from the closer.
  void step(const std::string& what, const std::function<void()>& fn);
  void process(KeyFrameId id, bool beside_mapping);
  void run_pending_global_ba();  // realtime: the deferred global BA of an accepted loop
  void adapt(bool force);
  void worker();

  std::unique_ptr<LoopCloser> closer_;
  MappingLink* mapping_;
  mutable std::mutex mutex_;  // queue, flags and stats_
  std::condition_variable queue_cv_, idle_cv_;
  std::deque<KeyFrameId> queue_;
  bool busy_ = false;
  bool stopping_ = false;
  std::thread thread_;
  LoopClosingStats stats_;  // a copy of the closer's, taken after each keyframe
  std::shared_ptr<const Vocabulary> vocabulary_;  // the closer's, copied after each swap
};

}  // namespace geoflow
