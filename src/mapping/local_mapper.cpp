#include "mapping/local_mapper.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "common/error.h"

namespace geoflow {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

bool has_depth(const KeyFrame& kf) {
  for (const KeyFrameCamera& cam : kf.cameras) {
    for (float d : cam.depth) {
      if (d > 0.0f) return true;
    }
  }
  return false;
}

}  // namespace

LocalMapper::LocalMapper(Map* map, std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                         const LocalMapperOptions& options)
    : map_(map),
      rig_(rig),
      frontend_(frontend),
      options_(options),
      builder_(rig, frontend, options.builder),
      triangulator_(rig, frontend, options.triangulation) {
  if (map_ == nullptr) throw Error("LocalMapper: null map");
  if (options_.local_window_size < 1) throw Error("LocalMapper: local_window_size must be >= 1");
  metric_ = options_.metric.value_or(triangulator_.has_overlap());
  if (options_.realtime) thread_ = std::thread([this] { worker(); });
}

LocalMapper::~LocalMapper() {
  try {
    stop();
  } catch (...) {
    // A worker failure was already recorded; a destructor must not throw.
  }
}

void LocalMapper::stop() {
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    stopping_ = true;
  }
  queue_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  rethrow_worker_error();
}

void LocalMapper::rethrow_worker_error() {
  std::exception_ptr error;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    std::swap(error, worker_error_);
  }
  if (error) std::rethrow_exception(error);
}

KeyFrameId LocalMapper::insert_keyframe(const Frame& frame) {
  rethrow_worker_error();
  std::unique_ptr<KeyFrame> kf = builder_.build(frame);  // describing needs no map lock
  KeyFrameId id = kNoKeyFrame;
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    const KeyFrameId newest = map_->newest_keyframe();
    if (kf->imu_from_previous && kf->imu_from_previous->t_start_ns() && newest != kNoKeyFrame &&
        *kf->imu_from_previous->t_start_ns() != map_->keyframe(newest)->t_ns) {
      throw Error("LocalMapper::insert_keyframe: the frame's pre-integration starts at " +
                  std::to_string(*kf->imu_from_previous->t_start_ns()) +
                  " ns, not at the newest keyframe's time " +
                  std::to_string(map_->keyframe(newest)->t_ns) + " ns");
    }
    id = map_->add_keyframe(std::move(kf));
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    ++stats_.keyframes_inserted;
    std::vector<cv::Mat>& images = pending_images_[id];
    for (const FrameCamera& c : frame.cameras) images.push_back(c.image);
  }
  process_keyframe(id);
  return id;
}

void LocalMapper::process_keyframe(KeyFrameId id) {
  bool queued = false;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (thread_.joinable() && !stopping_) {
      queue_.push_back(id);
      if (queued_up_to_ == kNoKeyFrame || id > queued_up_to_) queued_up_to_ = id;
      queued = true;
    }
  }
  if (queued) {
    queue_cv_.notify_one();
  } else {
    process(id);
  }
}

void LocalMapper::worker() {
  std::unique_lock<std::mutex> lock(state_mutex_);
  for (;;) {
    queue_cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) break;  // stopping with nothing left
    const KeyFrameId id = queue_.front();
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    try {
      process(id);
    } catch (...) {
      lock.lock();
      worker_error_ = std::current_exception();
      lock.unlock();
    }
    mark_mapped(id);  // also when process() returned early or failed: nobody waits forever
    lock.lock();
    busy_ = false;
    idle_cv_.notify_all();
  }
  idle_cv_.notify_all();
}

void LocalMapper::wait_until_idle() {
  {
    std::unique_lock<std::mutex> lock(state_mutex_);
    idle_cv_.wait(lock, [this] { return (queue_.empty() && !busy_) || !thread_.joinable(); });
  }
  rethrow_worker_error();
}

double LocalMapper::wait_until_pending_below(std::size_t limit) {
  if (limit == 0) throw Error("local mapper: the pending-keyframe limit must be at least 1");
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_lock<std::mutex> lock(state_mutex_);
    idle_cv_.wait(lock, [this, limit] { return queue_.size() + (busy_ ? 1 : 0) < limit || !thread_.joinable(); });
  }
  rethrow_worker_error();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

void LocalMapper::mark_mapped(KeyFrameId id) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (mapped_up_to_ == kNoKeyFrame || id > mapped_up_to_) mapped_up_to_ = id;
  idle_cv_.notify_all();
}

double LocalMapper::wait_until_mapped(KeyFrameId id) {
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_lock<std::mutex> lock(state_mutex_);
    idle_cv_.wait(lock, [this, id] {
      const bool never_queued = queued_up_to_ == kNoKeyFrame || id > queued_up_to_;
      return never_queued || (mapped_up_to_ != kNoKeyFrame && mapped_up_to_ >= id) || worker_error_ ||
             !thread_.joinable();
    });
  }
  rethrow_worker_error();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

std::size_t LocalMapper::queue_size() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return queue_.size() + (busy_ ? 1 : 0);
}

bool LocalMapper::imu_initialized() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return imu_initialized_;
}

void LocalMapper::set_imu_initialized(bool initialized) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  imu_initialized_ = initialized;
  stats_.imu_initialized = initialized;
  map_->set_inertial(initialized);
  // A map declared initialised keeps its frame: no later re-alignment.
  imu_refinements_done_ = initialized ? options_.imu_refine_at_s.size() : 0;
}

int LocalMapper::imu_generation() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return imu_generation_;
}

std::optional<ImuInitializationEvent> LocalMapper::last_imu_initialization() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return last_imu_event_;
}

LocalMappingStats LocalMapper::stats() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return stats_;
}

void LocalMapper::process(KeyFrameId id) {
  const auto start = std::chrono::steady_clock::now();
  LocalMappingStats step;
  std::vector<cv::Mat> images;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    const auto it = pending_images_.find(id);
    if (it != pending_images_.end()) {
      images = std::move(it->second);
      pending_images_.erase(it);
    }
  }
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    const KeyFrame* kf = map_->keyframe(id);
    if (kf == nullptr || kf->bad) {
      // Culled while it waited in the queue.
      std::lock_guard<std::mutex> state(state_mutex_);
      ++stats_.keyframes_processed;
      return;
    }
    if (!options_.metric.has_value() && !metric_ && has_depth(*kf)) metric_ = true;
    step.last_new_points = triangulate(id, images, &step.last_triangulation);
    step.last_culled_points = cull_recent_points();
    if (frontend_ != nullptr) step.last_fusion = fuse_with_neighbours(map_, *rig_, *frontend_, id, options_.fusion);
  }
  ++processed_count_;
  if (options_.use_imu) try_imu_initialization();
  if (options_.local_ba) run_local_ba(id, &step);
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    step.last_culled_keyframes = cull_keyframes(id);
  }

  std::lock_guard<std::mutex> lock(state_mutex_);
  ++stats_.keyframes_processed;
  stats_.last_process_ms = elapsed_ms(start);
  stats_.last_triangulation = step.last_triangulation;
  stats_.last_new_points = step.last_new_points;
  stats_.last_culled_points = step.last_culled_points;
  stats_.last_culled_keyframes = step.last_culled_keyframes;
  stats_.last_fusion = step.last_fusion;
  stats_.total_fused_points += step.last_fusion.fused;
  stats_.total_fusion_observations += step.last_fusion.observations_added;
  stats_.total_new_points += step.last_new_points;
  stats_.total_culled_points += step.last_culled_points;
  stats_.total_culled_keyframes += step.last_culled_keyframes;
  if (options_.local_ba) {
    stats_.last_ba = step.last_ba;
    stats_.last_local_ba_ms = step.last_local_ba_ms;
    stats_.total_local_ba_ms += step.last_local_ba_ms;
    stats_.last_removed_observations = step.last_removed_observations;
  }
}

int LocalMapper::triangulate(KeyFrameId id, const std::vector<cv::Mat>& images, TriangulationStats* stats) {
  // Tracks are searched over the covisible keyframes and the newest ones in time (a track
  // without a point yet has no covisibility).
  std::vector<KeyFrameId> others = map_->local_keyframes(id, options_.triangulation_keyframes);
  KeyFrameId k = map_->keyframe(id)->previous;
  for (int n = 0; n < options_.triangulation_keyframes && k != kNoKeyFrame; ++n) {
    others.push_back(k);
    k = map_->keyframe(k)->previous;
  }
  std::vector<MapPointId> created;
  if (metric_) created = triangulator_.triangulate_across_cameras(map_, id, stats, images.empty() ? nullptr : &images);
  const std::vector<MapPointId> from_depth = triangulator_.points_from_depth(map_, id, stats);
  created.insert(created.end(), from_depth.begin(), from_depth.end());
  const std::vector<MapPointId> from_tracks = triangulator_.triangulate_tracks(map_, id, others, stats);
  created.insert(created.end(), from_tracks.begin(), from_tracks.end());
  for (MapPointId pid : created) recent_points_.emplace_back(pid, processed_count_);
  return static_cast<int>(created.size());
}

int LocalMapper::cull_recent_points() {
  const int min_observations = metric_.load() ? 3 : 2;
  int culled = 0;
  std::vector<std::pair<MapPointId, int64_t>> kept;
  for (const auto& [pid, created] : recent_points_) {
    MapPoint* p = map_->point(pid);
    if (p == nullptr || p->bad) continue;
    const int64_t age = processed_count_ - created;
    int observations = static_cast<int>(p->observations.size());
    for (const PointObservation& o : p->observations) {
      const KeyFrame* kf = map_->keyframe(o.keyframe);
      if (kf != nullptr && kf->cameras[static_cast<std::size_t>(o.camera)].depth[static_cast<std::size_t>(o.keypoint)] > 0.0f) {
        ++observations;  // a depth measurement counts as a second view (ORB-SLAM's RGB-D)
      }
    }
    if (p->found_ratio() < options_.min_found_ratio ||
        (age >= options_.recent_point_keyframes && observations < min_observations)) {
      map_->erase_point(pid);
      ++culled;
    } else if (age <= options_.recent_point_keyframes) {
      kept.emplace_back(pid, created);
    }
  }
  recent_points_ = std::move(kept);
  return culled;
}

int LocalMapper::cull_keyframes(KeyFrameId id) {
  if (!options_.cull_keyframes) return 0;
  if (options_.use_imu) {
    const std::size_t refinements = std::min(options_.cull_after_refinements, imu_refinements_planned());
    if (!metric() || (scale_from_imu_ && imu_refinements_done_ < refinements)) return 0;
  }
  std::set<KeyFrameId> protected_ids;
  KeyFrameId k = map_->newest_keyframe();
  for (int n = 0; n < options_.protected_newest_keyframes && k != kNoKeyFrame; ++n) {
    protected_ids.insert(k);
    k = map_->keyframe(k)->previous;
  }
  std::vector<KeyFrameId> candidates = map_->local_keyframes(id, options_.local_window_size);
  std::sort(candidates.begin(), candidates.end());
  const bool with_imu = options_.use_imu;
  int culled = 0;
  for (KeyFrameId c : candidates) {
    const KeyFrame* kf = map_->keyframe(c);
    if (kf == nullptr || kf->bad || kf->fixed || kf->previous == kNoKeyFrame ||
        kf->next == kNoKeyFrame || protected_ids.count(c) != 0) {
      continue;
    }
    if (with_imu && kf->imu_from_previous) {
      const double gap_s =
          1e-9 * static_cast<double>(map_->keyframe(kf->next)->t_ns - map_->keyframe(kf->previous)->t_ns);
      if (gap_s > options_.max_imu_keyframe_gap_s) continue;
    }
    int total = 0, redundant = 0;
    for (const KeyFrameCamera& cam : kf->cameras) {
      for (std::size_t i = 0; i < cam.size(); ++i) {
        const MapPoint* p = cam.point_ids[i] == kNoMapPoint ? nullptr : map_->point(cam.point_ids[i]);
        if (p == nullptr || p->bad) continue;
        ++total;
        const int octave = cam.features.keypoints[i].octave;
        std::set<KeyFrameId> observers;
        for (const PointObservation& o : p->observations) {
          if (o.keyframe == c || observers.count(o.keyframe) != 0) continue;
          const KeyFrame* other = map_->keyframe(o.keyframe);
          const int other_octave = other->cameras[static_cast<std::size_t>(o.camera)]
                                       .features.keypoints[static_cast<std::size_t>(o.keypoint)].octave;
          if (other_octave <= octave + 1) observers.insert(o.keyframe);
        }
        if (static_cast<int>(observers.size()) >= options_.redundant_min_observers) ++redundant;
      }
    }
    if (total > 0 && redundant > options_.redundant_keyframe_ratio * total) {
      if (map_->erase_keyframe(c)) ++culled;
    }
  }
  return culled;
}

}  // namespace geoflow
