#include "mapping/local_mapper.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "backend/bundle_adjustment.h"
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

SE3 ImuInitializationEvent::transform_pose(const SE3& T_w_b_old) const {
  const SE3 T_w_c = T_w_b_old * T_b_c0;
  const Eigen::Quaterniond q(R);
  const SE3 T_new_c(q * T_w_c.quaternion(), scale * (R * T_w_c.translation()));
  return T_new_c * T_b_c0.inverse();
}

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
    step.last_new_points = triangulate(id, &step.last_triangulation);
    step.last_culled_points = cull_recent_points();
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

int LocalMapper::triangulate(KeyFrameId id, TriangulationStats* stats) {
  // Tracks are searched over the covisible keyframes and the newest ones in time (a track
  // without a point yet has no covisibility).
  std::vector<KeyFrameId> others = map_->local_keyframes(id, options_.triangulation_keyframes);
  KeyFrameId k = map_->keyframe(id)->previous;
  for (int n = 0; n < options_.triangulation_keyframes && k != kNoKeyFrame; ++n) {
    others.push_back(k);
    k = map_->keyframe(k)->previous;
  }
  std::vector<MapPointId> created = triangulator_.triangulate_across_cameras(map_, id, stats);
  const std::vector<MapPointId> from_depth = triangulator_.points_from_depth(map_, id, stats);
  created.insert(created.end(), from_depth.begin(), from_depth.end());
  const std::vector<MapPointId> from_tracks = triangulator_.triangulate_tracks(map_, id, others, stats);
  created.insert(created.end(), from_tracks.begin(), from_tracks.end());
  for (MapPointId pid : created) recent_points_.emplace_back(pid, processed_count_);
  return static_cast<int>(created.size());
}

int LocalMapper::cull_recent_points() {
  const int min_observations = metric_ ? 3 : 2;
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

void LocalMapper::run_local_ba(KeyFrameId id, LocalMappingStats* stats) {
  std::vector<KeyFrameId> window;
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    const KeyFrame* kf = map_->keyframe(id);
    if (kf == nullptr || kf->bad) return;
    window = map_->local_keyframes(id, options_.local_window_size);
    if (options_.use_imu && imu_initialized()) {
      // The inertial window is the newest keyframes in time (ORB-SLAM3).
      KeyFrameId k = kf->previous;
      for (int n = 1; n < options_.local_window_size && k != kNoKeyFrame; ++n) {
        if (std::find(window.begin(), window.end(), k) == window.end()) window.push_back(k);
        k = map_->keyframe(k)->previous;
      }
    }
  }
  stats->last_ba = run_ba(window, false, options_.ba.max_iterations, &stats->last_removed_observations,
                          &stats->last_local_ba_ms);
}

BaReport LocalMapper::run_ba(const std::vector<KeyFrameId>& window_ids, bool global, int iterations,
                             int* removed_observations, double* solve_ms) {
  std::unique_lock<std::mutex> lock(map_->update_mutex());
  const bool with_imu = options_.use_imu && imu_initialized();
  std::set<KeyFrameId> window_set;
  if (global) {
    for (KeyFrameId k : map_->keyframe_ids()) window_set.insert(k);
  } else {
    for (KeyFrameId k : window_ids) {
      const KeyFrame* kf = map_->keyframe(k);
      if (kf != nullptr && !kf->bad) window_set.insert(k);
    }
  }
  if (window_set.empty()) return {};
  const std::vector<MapPointId> points =
      map_->points_seen_by(std::vector<KeyFrameId>(window_set.begin(), window_set.end()));

  // Keyframes of the problem: the window, every other keyframe that sees its points (fixed),
  // and the keyframes before window keyframes for their IMU edges (fixed unless in the window).
  std::set<KeyFrameId> problem_set = window_set;
  std::map<KeyFrameId, int> outside;  // observations of window points by other keyframes
  for (MapPointId pid : points) {
    for (const PointObservation& o : map_->point(pid)->observations) {
      if (window_set.count(o.keyframe) == 0) ++outside[o.keyframe];
    }
  }
  // The most-observing ones (ties: the newer) hold the window in place; more add cost, little
  // information.
  std::vector<std::pair<int, KeyFrameId>> ranked;
  for (const auto& [k, n] : outside) ranked.emplace_back(n, k);
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second > b.second;
  });
  const std::size_t max_fixed =
      global ? ranked.size() : static_cast<std::size_t>(std::max(0, options_.max_fixed_keyframes));
  for (std::size_t i = 0; i < ranked.size() && i < max_fixed; ++i) problem_set.insert(ranked[i].second);
  if (with_imu) {
    for (KeyFrameId k : window_set) {
      const KeyFrame* kf = map_->keyframe(k);
      if (kf->previous != kNoKeyFrame && kf->imu_from_previous) problem_set.insert(kf->previous);
    }
  }

  BaProblem problem;
  problem.rig = rig_.get();
  std::map<KeyFrameId, int> kf_index;
  std::vector<KeyFrameId> kf_of;
  std::vector<int> window;
  for (KeyFrameId k : problem_set) {
    const KeyFrame& kf = *map_->keyframe(k);
    BaKeyframe b;
    b.t_ns = kf.t_ns;
    b.T_w_b = kf.T_w_b;
    b.v_w = kf.v_w;
    b.bias = kf.bias;
    b.fixed = kf.fixed;
    kf_index[k] = static_cast<int>(problem.keyframes.size());
    if (window_set.count(k) != 0) window.push_back(static_cast<int>(problem.keyframes.size()));
    problem.keyframes.push_back(b);
    kf_of.push_back(k);
  }
  std::map<MapPointId, int> point_index;
  for (MapPointId pid : points) {
    point_index[pid] = static_cast<int>(problem.points.size());
    BaPoint p;
    p.P_w = map_->point(pid)->P_w;
    problem.points.push_back(p);
  }
  struct Link {
    KeyFrameId kf;
    int camera, keypoint;
    MapPointId point;
  };
  std::vector<Link> links;
  for (KeyFrameId k : problem_set) {
    const KeyFrame& kf = *map_->keyframe(k);
    for (int c = 0; c < static_cast<int>(kf.cameras.size()); ++c) {
      const KeyFrameCamera& cam = kf.cameras[static_cast<std::size_t>(c)];
      for (int i = 0; i < static_cast<int>(cam.size()); ++i) {
        auto it = point_index.find(cam.point_ids[static_cast<std::size_t>(i)]);
        if (it == point_index.end()) continue;
        const Keypoint& kp = cam.features.keypoints[static_cast<std::size_t>(i)];
        BaObservation o;
        o.keyframe = kf_index[k];
        o.camera = c;
        o.point = it->second;
        o.uv = kp.uv.cast<double>();
        o.octave = kp.octave;
        o.depth = cam.depth[static_cast<std::size_t>(i)];
        problem.observations.push_back(o);
        links.push_back({k, c, i, it->first});
      }
    }
  }
  if (with_imu) {
    for (KeyFrameId k : problem_set) {
      const KeyFrame& kf = *map_->keyframe(k);
      if (!kf.imu_from_previous || kf.previous == kNoKeyFrame) continue;
      auto from = kf_index.find(kf.previous);
      if (from == kf_index.end()) continue;
      if (window_set.count(k) == 0 && window_set.count(kf.previous) == 0) continue;
      problem.imu_edges.push_back({from->second, kf_index[k], *kf.imu_from_previous});
    }
  }
  if (problem.observations.empty() && problem.imu_edges.empty()) return {};
  lock.unlock();

  BaOptions ba = options_.ba;
  ba.max_iterations = iterations;
  const auto start = std::chrono::steady_clock::now();
  const BaReport report = global ? global_bundle_adjustment(&problem, ba)
                                 : local_bundle_adjustment(&problem, window, ba);
  if (solve_ms != nullptr) *solve_ms = elapsed_ms(start);

  lock.lock();
  for (int i : window) {
    KeyFrame* kf = map_->keyframe(kf_of[static_cast<std::size_t>(i)]);
    if (kf == nullptr || kf->bad || kf->fixed) continue;
    const BaKeyframe& b = problem.keyframes[static_cast<std::size_t>(i)];
    kf->T_w_b = b.T_w_b;
    if (with_imu) {
      kf->v_w = b.v_w;
      kf->bias = b.bias;
    }
  }
  for (const BaImuEdge& e : problem.imu_edges) {
    KeyFrame* to = map_->keyframe(kf_of[static_cast<std::size_t>(e.to)]);
    if (to != nullptr && !to->bad && to->previous == kf_of[static_cast<std::size_t>(e.from)]) {
      to->imu_from_previous = e.preintegration;  // re-integrated at the new bias
    }
  }
  for (const auto& [pid, index] : point_index) {
    MapPoint* p = map_->point(pid);
    if (p == nullptr || p->bad || problem.points[static_cast<std::size_t>(index)].fixed) continue;
    p->P_w = problem.points[static_cast<std::size_t>(index)].P_w;
  }
  int removed = 0;
  for (std::size_t o = 0; o < links.size() && o < report.outlier.size(); ++o) {
    if (!report.outlier[o]) continue;
    const Link& l = links[o];
    const KeyFrame* kf = map_->keyframe(l.kf);
    if (kf == nullptr || kf->bad) continue;
    if (kf->cameras[static_cast<std::size_t>(l.camera)].point_ids[static_cast<std::size_t>(l.keypoint)] != l.point) continue;
    map_->erase_observation(l.point, l.kf, l.camera, l.keypoint);
    ++removed;
  }
  for (const auto& [pid, index] : point_index) {
    const MapPoint* p = map_->point(pid);
    if (p != nullptr && !p->bad) map_->update_point_statistics(pid);
  }
  if (removed_observations != nullptr) *removed_observations = removed;
  return report;
}

int LocalMapper::cull_keyframes(KeyFrameId id) {
  if (!options_.cull_keyframes) return 0;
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

void LocalMapper::try_imu_initialization() {
  std::unique_lock<std::mutex> lock(map_->update_mutex());
  const KeyFrameId oldest = map_->oldest_keyframe();
  const KeyFrameId newest = map_->newest_keyframe();
  if (oldest == kNoKeyFrame) return;
  const double span_s = 1e-9 * static_cast<double>(map_->keyframe(newest)->t_ns - map_->keyframe(oldest)->t_ns);
  const bool initialized = imu_initialized();
  // Metric maps keep the first alignment: only the scale of a monocular map needs more data.
  if (initialized && (metric_ || imu_refinements_done_ >= options_.imu_refine_at_s.size() ||
                      span_s < options_.imu_refine_at_s[imu_refinements_done_])) {
    return;
  }
  if (!initialized && span_s < options_.imu_init_min_duration_s) return;

  // The longest chain of keyframes joined by pre-integrations, ending at the newest.
  std::vector<KeyFrameId> chain{newest};
  while (true) {
    const KeyFrame* kf = map_->keyframe(chain.back());
    if (!kf->imu_from_previous || kf->previous == kNoKeyFrame) break;
    chain.push_back(kf->previous);
  }
  std::reverse(chain.begin(), chain.end());
  if (static_cast<int>(chain.size()) < options_.imu_init_min_keyframes) return;
  const double chain_s = 1e-9 * static_cast<double>(map_->keyframe(chain.back())->t_ns - map_->keyframe(chain.front())->t_ns);
  if (!initialized && chain_s < options_.imu_init_min_duration_s) return;

  const SE3& T_b_c0 = rig_->T_b_c(0);
  std::vector<VisualInertialKeyframe> keyframes;
  std::vector<PreintegratedImu> preintegrations;
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const KeyFrame& kf = *map_->keyframe(chain[i]);
    keyframes.push_back({kf.t_ns, kf.T_w_b * T_b_c0});
    if (i > 0) preintegrations.push_back(*kf.imu_from_previous);
  }
  VisualInertialInitOptions opt = options_.imu_init;
  opt.T_b_c = T_b_c0;
  opt.fix_scale = metric_;
  ImuInitResult result;
  if (!initialized) {
    result = initialize_visual_inertial(keyframes, preintegrations, opt);
  } else {
    ImuInitResult previous;
    for (KeyFrameId k : chain) previous.velocities.push_back(map_->keyframe(k)->v_w);
    previous.bias = map_->keyframe(newest)->bias;
    opt.prior_bias = previous.bias;
    // The bias stays near the VI-BA's estimate: with a loose prior the inertial-only solve
    // trades accelerometer bias for scale over a few seconds of gentle motion.
    opt.accel_bias_prior_sigma = options_.imu_refine_bias_prior_sigma;
    opt.gyro_bias_prior_sigma = options_.imu_refine_bias_prior_sigma;
    result = refine_visual_inertial(keyframes, preintegrations, previous, opt);
  }
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    stats_.last_imu_init_message = result.success ? "ok" : result.failure_reason;
  }
  if (!result.success) {
    // A refinement that fails is not retried at this span; the first initialisation is.
    if (initialized) ++imu_refinements_done_;
    return;
  }

  // New frame: gravity-aligned (R = R_w_g^T) and metric (scale) for camera-0 centres and
  // points; body positions follow through the metric lever arm.
  ImuInitializationEvent event;
  event.scale = result.scale;
  event.R = result.R_w_g.transpose();
  event.bias = result.bias;
  event.T_b_c0 = T_b_c0;
  event.newest_keyframe = newest;
  std::map<KeyFrameId, Eigen::Vector3d> velocity;
  for (std::size_t i = 0; i < chain.size() && i < result.velocities.size(); ++i) {
    velocity[chain[i]] = result.velocities[i];
  }
  for (KeyFrameId k : map_->keyframe_ids()) {
    KeyFrame& kf = *map_->keyframe(k);
    auto v = velocity.find(k);
    kf.v_w = v != velocity.end() ? Eigen::Vector3d(event.R * v->second) : event.transform_velocity(kf.v_w);
    kf.T_w_b = event.transform_pose(kf.T_w_b);
    kf.bias = result.bias;
    if (kf.imu_from_previous) kf.imu_from_previous->reintegrate(result.bias);
  }
  for (const auto& [pid, p] : map_->all_points()) p->P_w = event.scale * (event.R * p->P_w);
  for (MapPointId pid : map_->point_ids()) map_->update_point_statistics(pid);
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    imu_initialized_ = true;
    stats_.imu_initialized = true;
    event.generation = ++imu_generation_;
    stats_.imu_generation = imu_generation_;
    last_imu_event_ = event;
  }
  if (initialized) ++imu_refinements_done_;
  lock.unlock();
  // Full visual-inertial BA in the new frame.
  run_ba({}, true, options_.global_ba_iterations, nullptr, nullptr);
}

}  // namespace geoflow
