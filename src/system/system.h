// The SLAM system that wires the pipeline: ORB front-end, Tracker (dual-stream tracking), Map,
// LocalMapper and initializer; one multi-frame in, one body pose out; realtime or deterministic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "features/orb/vocabulary.h"
#include "geometry/se3.h"
#include "imu/imu_types.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "map/map.h"
#include "system/progress_reporter.h"
#include "system/run_stats.h"
#include "system/sensor_setup.h"

namespace geoflow {

// What the system knows about the recording besides the images.
struct SystemSensors {
  Rig rig;
  bool has_imu = false;       // the recording has IMU samples (they arrive with each MultiFrame)
  ImuNoise imu_noise;         // the dataset's noise model (config overrides are applied on top)
  bool has_depth = false;     // MultiFrame::depth is filled
};

// The sensors of an open dataset: its rig, IMU (noise from its yaml, EuRoC ADIS16448 defaults
// with a warning when it has samples but no yaml) and depth.
SystemSensors sensors_from_reader(const DatasetReader& reader);

// The rig's first `count` cameras (count 0 or >= size: all); throws Error otherwise.
Rig first_cameras(const Rig& rig, int count);

// The pose the system gives one frame.
struct FrameEstimate {
  std::size_t index = 0;
  int64_t t_ns = 0;
  bool has_pose = false;        // false while the map is not initialised yet
  SE3 T_w_b;                    // body pose in the current map's world frame
  std::string status;           // tracking state name: not_initialized, tracking, lost, ...
  bool keyframe = false;        // a keyframe was made from this frame
  std::size_t map_index = 0;    // 0 for the first map, +1 for each new map after a loss
};

// How a run meets tracking losses and loaded maps (docs/multi_session.md).
struct SessionOptions {
  // Frames with features whose relocalization failed before a new map is started instead
  // (0.5 s at 20 Hz; 0: map on its own at once and merge once recognised). Black frames do
  // not count.
  int relocalization_patience_frames = 10;
  // A place-recognition vocabulary already loaded (the one a saved map carries): used instead of
  // reading loop.vocabulary, for relocalization, loop closure and merging.
  std::shared_ptr<const Vocabulary> vocabulary;
};

class System {
 public:
  // Throws Error when the configuration is invalid or the rig unusable, InputError for a
  // loop.vocabulary that cannot be read. With a vocabulary, a tracking loss that outlasts the
  // IMU coasting is first met by relocalization into the current map (docs/multi_session.md).
  System(const SystemSensors& sensors, const SystemConfig& config, const SessionOptions& sessions = SessionOptions());
  // A run that continues a saved map (load_map with this rig): it becomes map 0, the session
  // relocalizes into it and extends it, or maps on its own and merges into it once a keyframe
  // is verified against it. Needs loop.vocabulary (Error otherwise) and a map with keyframes.
  System(const SystemSensors& sensors, const SystemConfig& config, std::unique_ptr<Map> loaded_map,
         const SessionOptions& sessions = SessionOptions());
  ~System();
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  // Tracks one multi-frame (one image per rig camera, depth when the sensors have it, the IMU
  // samples since the previous frame). Timestamps must increase.
  FrameEstimate process(const MultiFrame& frame);
  // Waits for local mapping to finish the queued keyframes (realtime mode) and refreshes every
  // recorded pose from the final keyframe states. process() must not be called afterwards.
  void finish();

  // One pose per frame that has one, in the frame config.output asks for (body, or camera
  // trajectory_camera), keyframes only when output.keyframes_only. Poses of frames are expressed
  // relative to their reference keyframe, so refinement of the keyframes after tracking moves
  // them too (the values are final after finish()).
  Trajectory trajectory() const;
  // The same in the body frame, every frame with a pose.
  Trajectory body_trajectory() const;

  RunStats stats() const;
  // The map being built now (the last one after a tracking loss). Lock its update_mutex() while
  // local mapping may run (realtime mode, before finish()).
  const Map& current_map() const;
  std::size_t num_maps() const;
  // The first map: the loaded one when the run continues a saved map.
  const Map& first_map() const;
  ProgressSnapshot progress() const;
  const SensorSetup& setup() const;
  const SystemConfig& config() const;
  // The place-recognition vocabulary in use (null without one): what --save-map stores. With
  // loop.adapt_vocabulary, the one adapted to the run after its first retraining.
  std::shared_ptr<const Vocabulary> vocabulary() const;
  // loop.adapt_vocabulary (after finish()): retrains on the current map's keyframes when it has
  // more than the last retraining saw, so that --save-map stores a vocabulary of the whole
  // map. Returns whether the vocabulary changed.
  bool adapt_vocabulary_to_map();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace geoflow
