// The system's side of local mapping: builds the LocalMapper (and the map initializer the
// tracker calls) from the configuration, feeds it keyframes, and records its timings and the
// IMU-initialisation events that moved the map.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "camera/rig.h"
#include "features/frontend.h"
#include "imu/imu_types.h"
#include "io/config.h"
#include "map/frame.h"
#include "map/map.h"
#include "mapping/local_mapper.h"
#include "system/sensor_setup.h"
#include "tracking/tracker_initializer.h"

namespace geoflow {

class MotionInitializerAdapter;

struct MappingLinkOptions {
  SystemConfig config;
  SensorSetup setup;
  ImuNoise noise;
  bool deterministic = true;
};

// The mapper options the configuration and sensors mean.
LocalMapperOptions local_mapper_options(const MappingLinkOptions& options, const Rig& rig);

class MappingLink {
 public:
  // rig, frontend and map must outlive the link.
  MappingLink(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend, const MappingLinkOptions& options,
              Map* map);
  ~MappingLink();

  // What the tracker calls while it is not initialised: the mapping module's Initializer
  // (metric from one frame with overlapping cameras or depth, else two-view from motion).
  TrackerInitializer* initializer();
  // The tracker initialised on `frame`: the local mapper is made (metric or not, as the
  // initialisation was) and the initializer's newest keyframe goes to it.
  void on_initialized(const Frame& frame);

  struct InsertReport {
    bool inserted = false;
    KeyFrameId id = kNoKeyFrame;
    double mapping_ms = 0.0;   // deterministic: the keyframe's whole processing
    double local_ba_ms = 0.0;  // deterministic: its local BA
  };
  // Hands a keyframe to local mapping; a frame the mapper refuses (Error) is logged and skipped.
  InsertReport insert_keyframe(const Frame& frame);

  bool imu_initialized() const;
  // Runs fn with local mapping paused: keyframe insertion waits, and fn starts once the mapper
  // has processed its queue (loop correction must not race a local BA's write-back). Call it
  // from another thread than insert_keyframe's, or between insertions.
  void run_exclusive(const std::function<void()>& fn);
  // Blocks until local mapping is done with keyframe `id` (LocalMapper::wait_until_mapped): loop
  // closing queries a keyframe once its points are triangulated and adjusted.
  void wait_until_mapped(KeyFrameId id);
  // Every IMU initialisation / refinement of the current map so far, oldest first (polled).
  const std::vector<ImuInitializationEvent>& imu_events();

  // Finishes queued keyframes and stops the mapping thread (idempotent).
  void stop();
  // Continues with a new, empty map (after stop()).
  void switch_map(Map* map);
  // Continues in a map that already has keyframes (a loaded map, or an older map a newer one
  // was merged into) as map `map_index`: the maps after it are dropped from the IMU events
  // (their records were moved into it). metric / imu_initialized: what the map is.
  void continue_in_map(Map* map, std::size_t map_index, bool metric, bool imu_initialized);
  // While held, the initializer declines every frame.
  void hold_initializer(bool held);
  // Events of every map so far (index = map index).
  const std::vector<std::vector<ImuInitializationEvent>>& imu_events_per_map();

  // Per processed keyframe (realtime: sampled when the system polls), milliseconds.
  const std::vector<double>& mapping_times_ms() const { return mapping_ms_; }
  const std::vector<double>& local_ba_times_ms() const { return local_ba_ms_; }
  // Realtime: per inserted keyframe, how long the tracker waited for local mapping, before
  // (run.mapping_backlog) and after (run.wait_for_local_ba) handing it over.
  const std::vector<double>& backlog_waits_ms() const { return backlog_wait_ms_; }
  std::size_t keyframes_processed() const;

 private:
  // The mapper is made when the map is initialised: whether the map is metric is known then.
  void make_mapper(bool metric);
  void poll();

  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend* frontend_;
  MappingLinkOptions options_;
  Map* map_;
  std::unique_ptr<LocalMapper> mapper_;  // null until the current map is initialised
  std::unique_ptr<TrackerInitializer> initializer_;
  MotionInitializerAdapter* initializer_adapter_ = nullptr;  // initializer_ itself
  std::vector<std::vector<ImuInitializationEvent>> events_;  // per map
  int64_t seen_processed_ = 0;
  std::vector<double> mapping_ms_;
  std::vector<double> local_ba_ms_;
  std::vector<double> backlog_wait_ms_;
  std::size_t processed_before_ = 0;  // keyframes of earlier maps
  bool stopped_ = false;
  std::mutex insert_mutex_;  // held by insert_keyframe and run_exclusive
};

}  // namespace geoflow
