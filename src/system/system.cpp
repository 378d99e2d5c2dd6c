#include "system/system.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <mutex>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "imu/imu_propagation.h"
#include "map/map.h"
#include "system/frame_record.h"
#include "system/frontend_options.h"
#include "system/loop_link.h"
#include "system/mapping_link.h"
#include "system/timing_stats.h"
#include "tracking/tracker.h"
#include "tracking/tracking_options.h"

namespace geoflow {

SystemSensors sensors_from_reader(const DatasetReader& reader) {
  SystemSensors s;
  s.rig = reader.rig();
  s.has_imu = reader.has_imu();
  if (reader.imu_noise()) {
    s.imu_noise = *reader.imu_noise();
  } else if (s.has_imu) {
    spdlog::warn("{}: IMU samples without a noise model (imu0/sensor.yaml): using EuRoC's ADIS16448 densities",
                 reader.path());
  }
  s.has_depth = reader.has_depth();
  return s;
}

Rig first_cameras(const Rig& rig, int count) {
  if (count < 0) throw Error("camera count must be >= 0, got " + std::to_string(count));
  if (count == 0 || static_cast<std::size_t>(count) == rig.size()) return rig;
  if (static_cast<std::size_t>(count) > rig.size()) {
    throw Error("dataset.camera_count is " + std::to_string(count) + " but the rig has only " +
                std::to_string(rig.size()) + " cameras");
  }
  std::vector<RigCamera> cameras(rig.cameras().begin(), rig.cameras().begin() + count);
  return Rig(cameras);
}

namespace {

std::string status_name(TrackingState state) {
  std::string s = tracking_state_name(state);
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

}  // namespace

struct System::Impl {
  SystemConfig config;
  SystemSensors sensors;
  SensorSetup setup;
  std::shared_ptr<const Rig> rig;
  ImuNoise noise;
  bool deterministic = true;
  std::unique_ptr<FeatureFrontend> frontend;
  std::vector<std::unique_ptr<Map>> maps;  // the current one is the last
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

  std::vector<FrameRecord> records;
  RunStats stats;
  TrackingState last_state = TrackingState::kNotInitialized;
  bool was_tracking = false;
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
};

System::System(const SystemSensors& sensors, const SystemConfig& config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  validate_system_config(config);
  if (config.features.frontend != "orb") {
    throw Error("system: features.frontend '" + config.features.frontend + "' is not available (only orb)");
  }
  s.config = config;
  s.sensors = sensors;
  s.setup = determine_sensor_setup(sensors.rig, sensors.has_imu, sensors.has_depth, config);
  s.rig = std::make_shared<const Rig>(sensors.rig);
  s.noise = config.imu.apply_overrides(sensors.imu_noise);
  s.deterministic = config.run.mode == "deterministic";
  s.frontend = std::make_unique<OrbFrontend>(orb_options_from_config(config.features));

  s.maps.push_back(std::make_unique<Map>());
  s.maps.back()->set_rig(s.rig);
  s.maps_to_output.push_back(SE3());
  s.ties.emplace_back();

  MappingLinkOptions link;
  link.config = config;
  link.setup = s.setup;
  link.noise = s.noise;
  link.deterministic = s.deterministic;
  s.mapping = std::make_unique<MappingLink>(s.rig, s.frontend.get(), link, s.map());

  TrackingOptions tracking = tracking_options_from_config(config);
  tracking.use_imu = s.setup.use_imu;
  tracking.max_tracks_per_camera = config.tracking.max_tracks_per_camera;
  if (s.deterministic) tracking.threads = 1;  // one thread: nothing depends on scheduling
  s.tracker = std::make_unique<Tracker>(*s.rig, *s.frontend, tracking, s.noise, s.map(), s.mapping->initializer());
  s.loop = LoopLink::create(config, s.setup, s.deterministic, s.rig, *s.frontend, s.map(), s.mapping.get());
  s.stats.loop.active = s.loop != nullptr;

  s.stats.mode = s.setup.mode_name();
  s.stats.deterministic = s.deterministic;
  for (const RigCamera& c : s.rig->cameras()) s.stats.camera_names.push_back(c.name);
  s.stats.tracked_features.resize(s.rig->size());
  s.stats.tracked_points.resize(s.rig->size());
  s.stats.maps = 1;
  for (const std::string& name : stage_names()) s.stats.stage_ms[name];
}

System::~System() {
  if (impl_ && impl_->loop) impl_->loop->stop();
  if (impl_ && impl_->mapping) impl_->mapping->stop();
}

SE3 System::Impl::output_pose_at(int64_t t_ns) const {
  if (!coast.valid || coast.imu.empty() || t_ns <= coast.t_ns) return last_output_pose;
  try {
    const Eigen::Vector3d g_w(0.0, 0.0, -config.imu.gravity_magnitude);
    ImuSamples samples;
    samples.reserve(coast.imu.size() + 1);
    samples.push_back(coast.imu.front());
    samples.front().t_ns = coast.t_ns;  // the rate at the start stands for the first interval
    samples.insert(samples.end(), coast.imu.begin(), coast.imu.end());
    return propagate_imu(coast.state, coast.t_ns, coast.bias, samples, t_ns, g_w).T_w_b;
  } catch (const Error&) {
    return last_output_pose;  // a gap in the IMU
  }
}

void System::Impl::start_new_map() {
  if (loop) loop->wait_until_idle();
  mapping->stop();
  maps.push_back(std::make_unique<Map>());
  maps.back()->set_rig(rig);
  maps_to_output.push_back(maps_to_output.back());
  ties.emplace_back();
  mapping->switch_map(map());
  if (loop) loop->switch_map(map());
  tracker->start_new_map(map());
  need_map_alignment = has_last_output_pose;
  ++stats.maps;
  spdlog::warn("system: tracking lost for longer than {} s: starting map {}",
               tracker->options().max_coast_s, maps.size() - 1);
}

FrameEstimate System::Impl::process(const MultiFrame& input) {
  if (finished) throw Error("system: process() after finish()");
  if (!started) {
    clock.restart();
    started = true;
  }
  if (input.images.size() != rig->size()) {
    throw Error("system: frame " + std::to_string(input.index) + " has " + std::to_string(input.images.size()) +
                " images for a rig of " + std::to_string(rig->size()) + " cameras");
  }
  Stopwatch frame_clock;
  MultiFrame const* in = &input;
  MultiFrame filtered;
  if ((!setup.use_depth && !input.depth.empty()) || (!setup.use_imu && !input.imu.empty())) {
    filtered = input;  // cv::Mat copies share pixels
    if (!setup.use_depth) filtered.depth.clear();
    if (!setup.use_imu) filtered.imu.clear();
    in = &filtered;
  }

  TrackingResult result = tracker->process(*in);
  if (result.initialized_now) {
    mapping->on_initialized(result.frame);
    if (loop) {
      // The initializer's keyframes join the place database too: a loop closes on them.
      std::vector<KeyFrameId> ids;
      {
        std::lock_guard<std::mutex> lock(map()->update_mutex());
        ids = map()->keyframe_ids();
      }
      for (KeyFrameId id : ids) loop->on_keyframe(id);
    }
  }
  const std::size_t map_index = maps.size() - 1;
  const bool has_pose = result.state == TrackingState::kTracking || result.state == TrackingState::kLost;

  // The frame's record, relative to its reference keyframe as it is now (before local mapping
  // moves it).
  FrameRecord record;
  record.index = input.index;
  record.t_ns = input.t_ns;
  record.has_pose = has_pose;
  record.map_index = map_index;
  record.T_w_b = result.frame.T_w_b;
  record.reference = result.frame.reference_keyframe;
  record.imu_generation = mapping->imu_events().size();
  if (has_pose && record.reference != kNoKeyFrame) {
    std::lock_guard<std::mutex> lock(map()->update_mutex());
    const KeyFrame* kf = map()->keyframe(record.reference);
    if (kf != nullptr && !kf->bad) {
      record.T_ref_b = kf->T_w_b.inverse() * record.T_w_b;
    } else {
      record.reference = kNoKeyFrame;
    }
  }

  // Keyframes go to local mapping (inline, or queued for its thread in realtime mode).
  bool made_keyframe = false;
  double mapping_ms = 0.0, local_ba_ms = 0.0;
  if (result.keyframe.make && result.state == TrackingState::kTracking) {
    const MappingLink::InsertReport report = mapping->insert_keyframe(result.frame);
    made_keyframe = report.inserted;
    mapping_ms = report.mapping_ms;
    local_ba_ms = report.local_ba_ms;
    if (made_keyframe) {
      if (loop) loop->on_keyframe(report.id);  // after its local mapping (deterministic)
      ++stats.keyframes_created;
      ++stats.keyframe_reasons[keyframe_reason_name(result.keyframe.reason)];
    }
  }
  record.keyframe = made_keyframe;
  if (mapping->imu_initialized() && !tracker->imu_initialized()) tracker->set_imu_initialized(true);

  // Losses: IMU coasting is inside the tracker; when it runs out, a new map.
  if (result.state == TrackingState::kLost && was_tracking) ++stats.tracking_losses;
  if (result.state == TrackingState::kTracking) was_tracking = true;
  if (result.state == TrackingState::kLost) was_tracking = false;

  if (coast.valid) {
    for (const ImuSample& sample : in->imu) {
      if (sample.t_ns > coast.t_ns && (coast.imu.empty() || sample.t_ns > coast.imu.back().t_ns)) coast.imu.push_back(sample);
    }
  }
  if (has_pose && need_map_alignment) {
    // Tie the new map to the trajectory so far: its first pose continues the last output pose,
    // carried to this frame's time on the IMU.
    const SE3 tie = output_pose_at(input.t_ns);
    maps_to_output.back() = tie * record.T_w_b.inverse();
    ties.back().tied = true;
    ties.back().record = records.size();  // this record, pushed below
    ties.back().pose = tie;
    need_map_alignment = false;
  }
  if (has_pose) {
    last_output_pose = maps_to_output.back() * record.T_w_b;
    has_last_output_pose = true;
    if (setup.use_imu && tracker->imu_initialized()) {
      coast.valid = true;
      coast.t_ns = input.t_ns;
      coast.state.T_w_b = last_output_pose;
      coast.state.v_w = maps_to_output.back().rotation() * result.frame.v_w;
      coast.bias = result.frame.bias;
      coast.imu.clear();
    }
  }
  records.push_back(record);

  if (result.state == TrackingState::kNeedsNewMap) start_new_map();

  // Statistics.
  ++stats.frames;
  if (has_pose) ++stats.frames_with_pose;
  if (result.state != TrackingState::kTracking && result.state != TrackingState::kNotInitialized) ++stats.frames_lost;
  last_status = status_name(result.state);
  ++stats.status_counts[last_status];
  stats.stage_ms["extraction"].add(result.timings.extraction_ms);
  stats.stage_ms["flow"].add(result.timings.flow_ms);
  stats.stage_ms["stage1"].add(result.timings.stage1_ms);
  stats.stage_ms["stage2"].add(result.timings.stage2_ms);
  stats.stage_ms["motion_ba"].add(result.timings.motion_ba_ms);
  stats.stage_ms["tracking"].add(result.timings.total_ms);
  // CPU time of the tracker call on this thread: what it costs on one core, whatever the load.
  stats.stage_ms["tracking_cpu"].add(result.timings.cpu.total_ms);
  if (made_keyframe && deterministic) {
    stats.stage_ms["local_mapping"].add(mapping_ms);
    stats.stage_ms["local_ba"].add(local_ba_ms);
  }
  for (std::size_t k = 0; k < rig->size() && k < result.cameras.size(); ++k) {
    stats.tracked_features[k].add(result.cameras[k].tracks);
    stats.tracked_points[k].add(result.cameras[k].map_points);
  }
  last_state = result.state;
  stats.stage_ms["frame"].add(frame_clock.elapsed_ms());

  FrameEstimate estimate;
  estimate.index = input.index;
  estimate.t_ns = input.t_ns;
  estimate.has_pose = has_pose;
  estimate.T_w_b = record.T_w_b;
  estimate.status = last_status;
  estimate.keyframe = made_keyframe;
  estimate.map_index = map_index;
  return estimate;
}

FrameEstimate System::process(const MultiFrame& frame) { return impl_->process(frame); }

void System::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  s.mapping->stop();
  if (s.loop) s.loop->stop();
  s.finished = true;
  if (!s.deterministic) {
    for (double ms : s.mapping->mapping_times_ms()) s.stats.stage_ms["local_mapping"].add(ms);
    for (double ms : s.mapping->local_ba_times_ms()) s.stats.stage_ms["local_ba"].add(ms);
  }
  s.stats.wall_s = s.started ? s.clock.elapsed_ms() * 1e-3 : 0.0;
}

Trajectory System::body_trajectory() const {
  const Impl& s = *impl_;
  const std::vector<std::vector<ImuInitializationEvent>>& events = s.mapping->imu_events_per_map();
  std::vector<MapFrameOfReference> maps(s.maps.size());
  for (std::size_t m = 0; m < s.maps.size(); ++m) {
    maps[m].map = s.maps[m].get();
    if (m < events.size()) maps[m].imu_events = events[m];
    maps[m].T_out_w = s.maps_to_output[m];
    maps[m].tied = s.ties[m].tied;
    maps[m].tie_record = s.ties[m].record;
    maps[m].tie_pose = s.ties[m].pose;
  }
  return refine_frame_poses(s.records, maps, s.rig->T_b_c(0));
}

Trajectory System::trajectory() const {
  const Impl& s = *impl_;
  Trajectory body = body_trajectory();
  if (s.config.output.keyframes_only) {
    Trajectory kept;
    std::size_t r = 0;
    for (const StampedPose& p : body) {
      while (r < s.records.size() && s.records[r].t_ns < p.t_ns) ++r;
      if (r < s.records.size() && s.records[r].t_ns == p.t_ns && s.records[r].keyframe) kept.push_back(p);
    }
    body.swap(kept);
  }
  if (s.config.output.trajectory_frame == "camera") {
    const std::size_t k = static_cast<std::size_t>(s.config.output.trajectory_camera);
    if (k >= s.rig->size()) {
      throw Error("output.trajectory_camera is " + std::to_string(k) + " but the rig has " +
                  std::to_string(s.rig->size()) + " cameras");
    }
    for (StampedPose& p : body) p.T_w_b = p.T_w_b * s.rig->T_b_c(k);
  }
  return body;
}

RunStats System::stats() const {
  const Impl& s = *impl_;
  RunStats stats = s.stats;
  stats.keyframes = 0;
  stats.points = 0;
  for (const auto& m : s.maps) {
    std::lock_guard<std::mutex> lock(m->update_mutex());
    stats.keyframes += m->num_keyframes();
    stats.points += m->num_points();
  }
  if (s.loop) {
    const LoopClosingStats l = s.loop->stats();
    stats.loop.queries = static_cast<std::size_t>(l.queries);
    stats.loop.detected = static_cast<std::size_t>(l.detected);
    stats.loop.accepted = static_cast<std::size_t>(l.accepted);
    stats.loop.rejected = static_cast<std::size_t>(l.rejected);
    for (double ms : l.query_ms) stats.loop.query_ms.add(ms);
    for (double ms : l.correction_ms) stats.loop.correction_ms.add(ms);
    for (double ms : l.global_ba_ms) stats.loop.global_ba_ms.add(ms);
  }
  if (!s.finished && s.started) stats.wall_s = s.clock.elapsed_ms() * 1e-3;
  return stats;
}

ProgressSnapshot System::progress() const {
  const Impl& s = *impl_;
  ProgressSnapshot p;
  p.frame = s.stats.frames;
  p.losses = s.stats.tracking_losses;
  p.status = s.last_status;
  std::unique_lock<std::mutex> lock(s.maps.back()->update_mutex(), std::try_to_lock);
  if (lock.owns_lock()) {  // never wait for the mapper just to draw a progress bar
    s.shown_keyframes = s.maps.back()->num_keyframes();
    s.shown_points = s.maps.back()->num_points();
  }
  p.keyframes = s.shown_keyframes;
  p.points = s.shown_points;
  return p;
}

const Map& System::current_map() const { return *impl_->maps.back(); }
std::size_t System::num_maps() const { return impl_->maps.size(); }

const SensorSetup& System::setup() const { return impl_->setup; }
const SystemConfig& System::config() const { return impl_->config; }

}  // namespace geoflow
