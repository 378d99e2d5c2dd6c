#include "system/mapping_link.h"

#include <spdlog/spdlog.h>

#include <limits>
#include <string>

#include "common/error.h"
#include "system/motion_initializer_adapter.h"

namespace geoflow {

LocalMapperOptions local_mapper_options(const MappingLinkOptions& options, const Rig& rig) {
  const SystemConfig& c = options.config;
  LocalMapperOptions o;
  o.realtime = !options.deterministic;
  o.local_window_size = c.mapping.local_window_size;
  o.ba.max_iterations = c.mapping.local_ba_iterations;
  o.ba.scale_factor = c.features.scale_factor;
  o.ba.use_depth = options.setup.use_depth;
  o.ba.min_depth = c.depth.min_depth_m;
  o.ba.max_depth = c.depth.max_depth_m;
  o.ba.gravity_w = Eigen::Vector3d(0.0, 0.0, -c.imu.gravity_magnitude);
  // A wall-clock cap would make the result depend on the machine's load.
  if (options.deterministic) o.ba.max_solver_time_s = std::numeric_limits<double>::max();
  o.redundant_keyframe_ratio = c.mapping.redundant_keyframe_ratio;
  o.fusion.enabled = c.mapping.fuse_neighbours;
  o.use_imu = options.setup.use_imu;
  o.imu_init.gravity_magnitude = c.imu.gravity_magnitude;
  o.triangulation.min_parallax_deg = c.mapping.min_triangulation_angle_deg;
  o.triangulation.epipolar_threshold_deg = c.tracking.epipolar_threshold_deg;
  o.triangulation.min_depth_m = c.depth.min_depth_m;
  o.triangulation.max_depth_m = c.depth.max_depth_m;
  o.builder.pyramid_levels = c.features.pyramid_levels;
  o.builder.scale_factor = static_cast<float>(c.features.scale_factor);
  o.builder.depth_validity.min_depth_m = c.depth.min_depth_m;
  o.builder.depth_validity.max_depth_m = c.depth.max_depth_m;
  (void)rig;
  return o;
}

MappingLink::MappingLink(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                         const MappingLinkOptions& options, Map* map)
    : rig_(std::move(rig)), frontend_(frontend), options_(options), map_(map) {
  if (map_ == nullptr) throw Error("mapping link: null map");
  const LocalMapperOptions mapper = local_mapper_options(options_, *rig_);
  InitializerOptions init;
  init.use_imu = options_.setup.use_imu;
  init.imu_noise = options_.noise;
  init.builder = mapper.builder;
  init.triangulation = mapper.triangulation;
  init.relative_pose.seed = static_cast<uint64_t>(options_.config.run.seed);
  initializer_adapter_ = new MotionInitializerAdapter(rig_, frontend_, init);
  initializer_.reset(initializer_adapter_);  // the tracker keeps it for the whole run
  events_.emplace_back();
}

MappingLink::~MappingLink() { stop(); }

void MappingLink::make_mapper(bool metric) {
  LocalMapperOptions o = local_mapper_options(options_, *rig_);
  o.metric = metric;
  mapper_ = std::make_unique<LocalMapper>(map_, rig_, frontend_, o);
  seen_processed_ = 0;
  stopped_ = false;
}

TrackerInitializer* MappingLink::initializer() { return initializer_.get(); }

void MappingLink::on_initialized(const Frame& frame) {
  (void)frame;
  if (initializer_adapter_->keyframes().empty()) return;
  if (mapper_) stop();  // cannot happen within one map; keep the old mapper's work consistent
  make_mapper(initializer_adapter_->metric());
  mapper_->process_keyframe(initializer_adapter_->keyframes().back());
  poll();
}

MappingLink::InsertReport MappingLink::insert_keyframe(const Frame& frame) {
  InsertReport report;
  if (!mapper_) return report;  // not initialised
  const int backlog = options_.config.run.mapping_backlog;
  const bool wait_before = !options_.deterministic && backlog > 0;
  const bool wait_after = !options_.deterministic && options_.config.run.wait_for_local_ba;
  double waited_ms = 0.0;
  if (wait_before) {
    // Outside insert_mutex_: the loop thread's run_exclusive holds it while the mapper drains.
    waited_ms += mapper_->wait_until_pending_below(static_cast<std::size_t>(backlog));
  }
  try {
    std::lock_guard<std::mutex> lock(insert_mutex_);
    report.id = mapper_->insert_keyframe(frame);
    report.inserted = true;
  } catch (const Error& e) {
    spdlog::warn("system: keyframe at frame {} not inserted: {}", frame.index, e.what());
    return report;
  }
  if (wait_after) waited_ms += mapper_->wait_until_mapped(report.id);
  if (wait_before || wait_after) backlog_wait_ms_.push_back(waited_ms);
  if (options_.deterministic) {
    const LocalMappingStats s = mapper_->stats();
    report.mapping_ms = s.last_process_ms;
    report.local_ba_ms = s.last_local_ba_ms;
    const TriangulationStats& t = s.last_triangulation;
    spdlog::debug("mapping: keyframe {} (frame {}): {} new points (tracks {} of {} tried, {} attached; cameras {} of {} "
                  "matches, {} attached, {} refined, {} unaligned; depth {}; rejected parallax {} geometry {}), {} culled, "
                  "{} fused and {} observations added with {} neighbours",
                  report.id, frame.index, s.last_new_points, t.track_points, t.tracks_tried, t.track_attached,
                  t.cross_camera_points, t.cross_camera_matches, t.cross_camera_attached, t.cross_camera_refined, t.cross_camera_unrefined, t.depth_points,
                  t.rejected_parallax, t.rejected_geometry, s.last_culled_points, s.last_fusion.fused,
                  s.last_fusion.observations_added, s.last_fusion.targets);
  }
  poll();
  return report;
}

void MappingLink::poll() {
  if (!mapper_) return;
  const LocalMappingStats s = mapper_->stats();
  if (s.keyframes_processed > seen_processed_) {
    // Realtime: the thread may have finished several since the last poll; the last one's
    // times stand for them all.
    for (int64_t i = seen_processed_; i < s.keyframes_processed; ++i) {
      mapping_ms_.push_back(s.last_process_ms);
      local_ba_ms_.push_back(s.last_local_ba_ms);
    }
    seen_processed_ = s.keyframes_processed;
  }
  const std::optional<ImuInitializationEvent> event = mapper_->last_imu_initialization();
  std::vector<ImuInitializationEvent>& list = events_.back();
  if (event && (list.empty() || list.back().generation != event->generation)) {
    list.push_back(*event);
    spdlog::info("system: IMU {} at keyframe {}: scale {:.17g}, gyro bias {:.3g} rad/s, accel bias {:.3g} m/s^2",
                 event->generation == 1 ? "initialised" : "refined", event->newest_keyframe, event->scale,
                 event->bias.b_g.norm(), event->bias.b_a.norm());
  }
}

bool MappingLink::imu_initialized() const { return mapper_ && mapper_->imu_initialized(); }

void MappingLink::run_exclusive(const std::function<void()>& fn) {
  std::lock_guard<std::mutex> lock(insert_mutex_);
  if (mapper_) mapper_->wait_until_idle();
  fn();
}

void MappingLink::wait_until_mapped(KeyFrameId id) {
  std::lock_guard<std::mutex> lock(insert_mutex_);  // mapper_ is not replaced meanwhile
  if (mapper_) mapper_->wait_until_mapped(id);
}

const std::vector<ImuInitializationEvent>& MappingLink::imu_events() {
  poll();
  return events_.back();
}

const std::vector<std::vector<ImuInitializationEvent>>& MappingLink::imu_events_per_map() {
  if (!stopped_) poll();
  return events_;
}

void MappingLink::stop() {
  if (stopped_ || !mapper_) return;
  mapper_->wait_until_idle();
  mapper_->stop();
  poll();
  stopped_ = true;
}

void MappingLink::switch_map(Map* map) {
  if (map == nullptr) throw Error("mapping link: null map");
  stop();
  processed_before_ += static_cast<std::size_t>(seen_processed_);
  seen_processed_ = 0;
  mapper_.reset();
  map_ = map;
  events_.emplace_back();
}

void MappingLink::continue_in_map(Map* map, std::size_t map_index, bool metric, bool imu_initialized) {
  if (map == nullptr) throw Error("mapping link: null map");
  if (map_index >= events_.size()) throw Error("mapping link: no map " + std::to_string(map_index));
  stop();
  processed_before_ += static_cast<std::size_t>(seen_processed_);
  seen_processed_ = 0;
  mapper_.reset();
  map_ = map;
  events_.resize(map_index + 1);
  make_mapper(metric);
  mapper_->set_imu_initialized(imu_initialized);
}

void MappingLink::hold_initializer(bool held) { initializer_adapter_->set_held(held); }

std::size_t MappingLink::keyframes_processed() const {
  return processed_before_ + static_cast<std::size_t>(seen_processed_);
}

}  // namespace geoflow
