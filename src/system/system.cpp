#include "system/system.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <mutex>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "imu/imu_propagation.h"
#include "io/imu_checks.h"
#include "map/map.h"
#include "system/frontend_options.h"
#include "system/system_impl.h"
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

System::System(const SystemSensors& sensors, const SystemConfig& config, const SessionOptions& sessions)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  if (sessions.relocalization_patience_frames < 0) throw Error("system: relocalization patience must be >= 0 frames");
  s.sessions = sessions;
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
  s.map_inertial.push_back(false);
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
  if (s.deterministic) tracking.threads = 1;  // one thread: nothing depends on scheduling
  s.tracker = std::make_unique<Tracker>(*s.rig, *s.frontend, tracking, s.noise, s.map(), s.mapping->initializer());
  s.load_place_vocabulary();
  s.loop = LoopLink::create(config, s.setup, s.deterministic, s.rig, *s.frontend, s.map(), s.mapping.get(),
                            s.vocabulary);
  s.set_up_relocalization();
  s.stats.loop.active = s.loop != nullptr;

  s.stats.mode = s.setup.mode_name();
  s.stats.deterministic = s.deterministic;
  for (const RigCamera& c : s.rig->cameras()) s.stats.camera_names.push_back(c.name);
  s.stats.tracked_features.resize(s.rig->size());
  s.stats.tracked_points.resize(s.rig->size());
  s.stats.anchor_aligned.resize(s.rig->size());
  s.stats.anchor_reset.resize(s.rig->size());
  s.stats.maps = 1;
  for (const std::string& name : stage_names()) s.stats.stage_ms[name];
  s.stats.sessions.relocalization_active = s.relocalizer != nullptr;
}

System::System(const SystemSensors& sensors, const SystemConfig& config, std::unique_ptr<Map> loaded_map,
               const SessionOptions& sessions)
    : System(sensors, config, sessions) {
  impl_->adopt_loaded_map(std::move(loaded_map));
}

System::~System() {
  if (impl_ && impl_->loop) impl_->loop->stop();
  if (impl_ && impl_->mapping) impl_->mapping->stop();
}

bool System::Impl::coast_state_at(int64_t t_ns, NavState* state) const {
  if (!coast.valid) return false;
  if (t_ns == coast.t_ns) {
    *state = coast.state;
    return true;
  }
  if (coast.imu.empty() || t_ns < coast.t_ns) return false;
  // Not across a gap in the IMU: integrating the last rate over seconds without samples is no
  // estimate (5 s cut from the images and the IMU gave a 5 m jump).
  const int64_t max_gap_ns = static_cast<int64_t>(kMaxImuGapS * 1e9);
  int64_t previous = coast.t_ns;
  for (const ImuSample& s : coast.imu) {
    if (s.t_ns > t_ns) break;
    if (s.t_ns - previous > max_gap_ns) return false;
    previous = s.t_ns;
  }
  if (t_ns - previous > max_gap_ns) return false;
  try {
    const Eigen::Vector3d g_w(0.0, 0.0, -config.imu.gravity_magnitude);
    ImuSamples samples;
    samples.reserve(coast.imu.size() + 1);
    samples.push_back(coast.imu.front());
    samples.front().t_ns = coast.t_ns;  // the rate at the start stands for the first interval
    samples.insert(samples.end(), coast.imu.begin(), coast.imu.end());
    *state = propagate_imu(coast.state, coast.t_ns, coast.bias, samples, t_ns, g_w);
    return true;
  } catch (const Error&) {
    return false;  // a gap in the IMU
  }
}

SE3 System::Impl::output_pose_at(int64_t t_ns) const {
  NavState state;
  return t_ns > coast.t_ns && coast_state_at(t_ns, &state) ? state.T_w_b : last_output_pose;
}

void System::Impl::start_new_map() {
  awaiting_relocalization = false;
  failed_relocalizations = 0;
  mapping->hold_initializer(false);
  if (loop) loop->wait_until_idle();
  mapping->stop();
  map_inertial.back() = mapping->imu_initialized();
  maps.push_back(std::make_unique<Map>());
  maps.back()->set_rig(rig);
  map_inertial.push_back(false);
  maps_to_output.push_back(maps_to_output.back());
  ties.emplace_back();
  mapping->switch_map(map());
  if (loop) loop->switch_map(map());
  tracker->start_new_map(map());
  need_map_alignment = has_last_output_pose;
  ++stats.maps;
  if (has_last_output_pose) {
    spdlog::warn("system: tracking lost for longer than {} s{}: starting map {}", tracker->options().max_coast_s,
                 relocalizer ? " and relocalization failed" : "", maps.size() - 1);
  } else {
    spdlog::warn("system: no relocalization into the loaded map: starting map {} (merged once it is recognised)",
                 maps.size() - 1);
  }
}

FrameEstimate System::Impl::process(const MultiFrame& input) {
  if (finished) throw Error("system: process() after finish()");
  if (!started) {
    clock.restart();
    started = true;
    first_t_ns = input.t_ns;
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
  if (spdlog::should_log(spdlog::level::debug)) {
    std::string cams;
    for (const CameraTrackingStats& c : result.cameras) {
      cams += fmt::format(" [tracks {} flowed {} det {} reatt {} s1rej {} epi {} baout {} s2out {} pts {} rec {}]", c.tracks,
                          c.flowed, c.detected, c.reattached, c.stage1_rejected, c.epipolar_rejected, c.ba_outliers,
                          c.stage2_outliers, c.map_points, c.recovered);
    }
    spdlog::debug("track {} t {:.3f}: {} inliers {}{}{}{}", input.index,
                  1e-9 * static_cast<double>(input.t_ns - first_t_ns), tracking_state_name(result.state),
                  result.map_inliers, result.repredicted ? " repredicted" : "",
                  result.recovery.empty() ? "" : " recovery " + result.recovery, cams);
  }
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
  if (coast.valid) {
    for (const ImuSample& sample : in->imu) {
      if (sample.t_ns > coast.t_ns && (coast.imu.empty() || sample.t_ns > coast.imu.back().t_ns)) coast.imu.push_back(sample);
    }
  }
  remember_imu(in->imu, input.t_ns);
  bool relocalized = false;
  KeyFrameId relocalized_keyframe = kNoKeyFrame;
  if (wants_relocalization(result.state)) relocalized = try_relocalization(&result, &relocalized_keyframe);
  const std::size_t map_index = maps.size() - 1;
  // A lost frame's pose is coasted (a guess) and ends max_coast_s after the last tracked frame,
  // whatever the tracker counts from: after a gap in the recording its first lost frame is
  // already past the limit, and a pose carried across the gap would be made up.
  const bool coasted = result.state == TrackingState::kLost;
  const bool past_coasting =
      coasted && has_tracked &&
      1e-9 * static_cast<double>(input.t_ns - last_tracked_t_ns) > tracker->options().max_coast_s;
  const bool has_pose = result.state == TrackingState::kTracking || (coasted && !past_coasting);
  if (result.state == TrackingState::kTracking) {
    has_tracked = true;
    last_tracked_t_ns = input.t_ns;
  }

  // The frame's record, relative to its reference keyframe as it is now (before local mapping
  // moves it).
  FrameRecord record;
  record.index = input.index;
  record.t_ns = input.t_ns;
  record.has_pose = has_pose;
  record.coasted = has_pose && coasted;
  record.map_index = map_index;
  record.T_w_b = result.frame.T_w_b;
  record.reference = result.frame.reference_keyframe;
  record.imu_generation = mapping->imu_events().size();
  record.world_revision = map()->world_revision();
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
  KeyFrameId made_id = kNoKeyFrame;
  double mapping_ms = 0.0, local_ba_ms = 0.0;
  if (relocalized) {
    made_keyframe = relocalized_keyframe != kNoKeyFrame;
    if (made_keyframe) {
      ++stats.keyframes_created;
      ++stats.keyframe_reasons["relocalization"];
    }
  } else if (result.keyframe.make && result.state == TrackingState::kTracking) {
    const Stopwatch insert_clock;
    const MappingLink::InsertReport report = mapping->insert_keyframe(result.frame);
    stats.stage_ms["keyframe_insert"].add(insert_clock.elapsed_ms());
    made_keyframe = report.inserted;
    made_id = report.id;
    mapping_ms = report.mapping_ms;
    local_ba_ms = report.local_ba_ms;
    if (made_keyframe) {
      imu_resume_at_next_keyframe = false;  // local mapping estimates its velocity
      if (loop) loop->on_keyframe(report.id);  // after its local mapping (deterministic)
      ++stats.keyframes_created;
      ++stats.keyframe_reasons[keyframe_reason_name(result.keyframe.reason)];
    }
  }
  if (relocalized && relocalized_keyframe != kNoKeyFrame) {
    record.reference = relocalized_keyframe;  // the keyframe made of this very frame
    record.T_ref_b = SE3();
  } else if (made_keyframe && made_id != kNoKeyFrame) {
    // The frame is that keyframe: it follows it exactly, instead of the previous keyframe plus
    // a relative pose measured while the map around them was still moving.
    record.reference = made_id;
    record.T_ref_b = SE3();
  }
  record.keyframe = made_keyframe;
  if (!imu_resume_at_next_keyframe && mapping->imu_initialized() && !tracker->imu_initialized()) {
    tracker->set_imu_initialized(true);
  }

  // Losses: IMU coasting is inside the tracker; when it runs out, a new map.
  if (result.state == TrackingState::kLost && was_tracking) ++stats.tracking_losses;
  if (result.state == TrackingState::kTracking) was_tracking = true;
  if (result.state == TrackingState::kLost) was_tracking = false;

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
  // A keyframe of a map started after a loss (or beside a loaded map) is queried against the
  // map before it: verified, the two merge and tracking goes on in the merged map.
  if (made_keyframe && !relocalized && maps.size() > 1) try_merge(result.frame, made_id);

  if (result.state == TrackingState::kNeedsNewMap ||
      (awaiting_relocalization && result.state == TrackingState::kNotInitialized)) {
    on_needs_new_map();
  }

  // Statistics.
  ++stats.frames;
  if (has_pose) ++stats.frames_with_pose;
  if (result.state != TrackingState::kTracking && result.state != TrackingState::kNotInitialized) ++stats.frames_lost;
  last_status = awaiting_relocalization ? "relocalizing" : relocalized ? "relocalized" : status_name(result.state);
  ++stats.status_counts[last_status];
  stats.stage_ms["extraction"].add(result.timings.extraction_ms);
  stats.stage_ms["flow"].add(result.timings.flow_ms);
  stats.stage_ms["stage1"].add(result.timings.stage1_ms);
  stats.stage_ms["stage2"].add(result.timings.stage2_ms);
  stats.stage_ms["motion_ba"].add(result.timings.motion_ba_ms);
  stats.stage_ms["recovery"].add(result.timings.recovery_ms);
  if (!result.recovery.empty()) ++stats.tracking_recovery[result.recovery];
  if (result.repredicted) ++stats.tracking_recovery["repredicted"];
  stats.stage_ms["tracking"].add(result.timings.total_ms);
  // CPU time of the tracker call on this thread: what it costs on one core, whatever the load.
  stats.stage_ms["tracking_cpu"].add(result.timings.cpu.total_ms);
  const auto minute = static_cast<std::size_t>(std::max<int64_t>(0, input.t_ns - first_t_ns) / 60'000'000'000);
  if (stats.tracking_cpu_per_minute.size() <= minute) stats.tracking_cpu_per_minute.resize(minute + 1);
  stats.tracking_cpu_per_minute[minute].add(result.timings.cpu.total_ms);
  const std::pair<const char*, double> stage_cpu[] = {{"extraction", result.timings.cpu.extraction_ms},
                                                      {"flow", result.timings.cpu.flow_ms},
                                                      {"stage1", result.timings.cpu.stage1_ms},
                                                      {"stage2", result.timings.cpu.stage2_ms},
                                                      {"motion_ba", result.timings.cpu.motion_ba_ms}};
  for (const auto& [name, ms] : stage_cpu) {
    std::vector<Series>& minutes = stats.stage_cpu_per_minute[name];
    if (minutes.size() <= minute) minutes.resize(minute + 1);
    minutes[minute].add(ms);
  }
  if (stats.keyframes_per_minute.size() <= minute) {
    // The first frame of a minute: the map as the previous minute left it.
    std::lock_guard<std::mutex> lock(map()->update_mutex());
    stats.keyframes_per_minute.resize(minute + 1, map()->num_keyframes());
    stats.points_per_minute.resize(minute + 1, map()->num_points());
  }
  if (made_keyframe && deterministic) {
    stats.stage_ms["local_mapping"].add(mapping_ms);
    stats.stage_ms["local_ba"].add(local_ba_ms);
  }
  for (std::size_t k = 0; k < rig->size() && k < result.cameras.size(); ++k) {
    stats.tracked_features[k].add(result.cameras[k].tracks);
    stats.tracked_points[k].add(result.cameras[k].map_points);
    stats.anchor_aligned[k].add(result.cameras[k].anchor_aligned);
    stats.anchor_reset[k].add(result.cameras[k].anchor_reset);
  }
  last_state = result.state;
  stats.stage_ms["frame"].add(frame_clock.elapsed_ms());

  FrameEstimate estimate;
  estimate.index = input.index;
  estimate.t_ns = input.t_ns;
  estimate.has_pose = has_pose;
  estimate.T_w_b = records.back().T_w_b;
  estimate.status = last_status;
  estimate.keyframe = made_keyframe;
  estimate.map_index = records.back().map_index;
  return estimate;
}

FrameEstimate System::process(const MultiFrame& frame) { return impl_->process(frame); }

void System::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  s.mapping->stop();
  if (s.loop) s.loop->stop();
  s.adopt_loop_vocabulary();
  s.finished = true;
  if (!s.deterministic) {
    for (double ms : s.mapping->mapping_times_ms()) s.stats.stage_ms["local_mapping"].add(ms);
    for (double ms : s.mapping->local_ba_times_ms()) s.stats.stage_ms["local_ba"].add(ms);
    for (double ms : s.mapping->backlog_waits_ms()) s.stats.stage_ms["keyframe_wait"].add(ms);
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
    stats.loop.closed = l.closed;
    stats.loop.adaptations = l.adaptations;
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
const Map& System::first_map() const { return *impl_->maps.front(); }
std::size_t System::num_maps() const { return impl_->maps.size(); }

const SensorSetup& System::setup() const { return impl_->setup; }
const SystemConfig& System::config() const { return impl_->config; }
std::shared_ptr<const Vocabulary> System::vocabulary() const { return impl_->vocabulary; }

bool System::adapt_vocabulary_to_map() {
  Impl& s = *impl_;
  if (!s.config.loop.adapt_vocabulary || !s.loop) return false;
  const std::shared_ptr<const Vocabulary> before = s.loop->vocabulary();
  s.loop->adapt_now();
  s.adopt_loop_vocabulary();
  return s.loop->vocabulary() != before;
}

}  // namespace geoflow
