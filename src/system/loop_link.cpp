#include "system/loop_link.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "features/orb/vocabulary_io.h"

namespace geoflow {
namespace {

// The angle the RANSAC threshold in pixels subtends at camera 0's image centre.
double pixels_to_angle(const Rig& rig, double pixels) {
  const CameraModel& m = rig.model(0);
  const Eigen::Vector2d c(0.5 * (m.width() - 1), 0.5 * (m.height() - 1));
  Eigen::Vector3d a, b;
  if (!m.unproject(c, &a) || !m.unproject(c + Eigen::Vector2d(pixels, 0.0), &b)) return 0.01;
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

}  // namespace

LoopCloserOptions loop_closer_options(const SystemConfig& config, const SensorSetup& setup, const Rig& rig,
                                      bool deterministic) {
  const LoopConfig& l = config.loop;
  LoopCloserOptions o;
  o.retrieval = l.retrieval == "reference_camera" ? PlaceRetrieval::kReferenceCamera : PlaceRetrieval::kUnified;
  o.query.exclude_recent_ns = static_cast<int64_t>(std::llround(l.min_time_gap_s * 1e9));
  o.min_keyframe_gap = l.min_keyframe_gap;
  o.consistency_queries = l.consistency_queries;
  o.max_verifications = l.candidates;
  o.keyframes_after_loop = l.keyframes_after_loop;
  o.adapt_vocabulary = l.adapt_vocabulary;
  o.adaptation.seed = static_cast<uint64_t>(config.run.seed);
  o.adaptation.threads = 1;  // tracking and local mapping keep the other cores
  o.verifier.min_inliers = l.min_inliers;
  o.verifier.pnp.max_iterations = l.ransac_iterations;
  o.verifier.pnp.max_angle_rad = pixels_to_angle(rig, l.ransac_threshold_px);
  o.verifier.pnp.seed = static_cast<uint64_t>(config.run.seed);
  // A single camera without depth has no metric scale of its own: its loops are verified in
  // Sim(3) and corrected by the 7-DoF graph until the IMU (if any) gives the scale.
  o.metric_scale = setup.metric_from_vision();
  o.verifier.sim3.seed = static_cast<uint64_t>(config.run.seed);
  o.verifier.sim3.max_iterations = l.ransac_iterations;
  o.verifier.ba.scale_factor = config.features.scale_factor;
  o.global_ba = l.global_ba;
  o.global_ba_max_keyframes = l.global_ba_max_keyframes;
  BaOptions& ba = o.global_ba_options;
  ba.max_iterations = l.global_ba_iterations;
  ba.scale_factor = config.features.scale_factor;
  ba.use_depth = setup.use_depth;
  ba.min_depth = config.depth.min_depth_m;
  ba.max_depth = config.depth.max_depth_m;
  ba.gravity_w = Eigen::Vector3d(0.0, 0.0, -config.imu.gravity_magnitude);
  ba.max_solver_time_s = 10.0;
  // Realtime: the global BA after a loop does not pause local mapping (LoopLink::worker).
  o.defer_global_ba = !deterministic;
  if (deterministic) {
    // A wall-clock cap would make the result depend on the machine's load.
    constexpr double kNoCap = std::numeric_limits<double>::max();
    ba.max_solver_time_s = kNoCap;
    o.verifier.ba.max_solver_time_s = kNoCap;
    o.correction.pose_graph.max_solver_time_s = kNoCap;
  }
  return o;
}

std::unique_ptr<LoopLink> LoopLink::create(const SystemConfig& config, const SensorSetup& setup, bool deterministic,
                                           std::shared_ptr<const Rig> rig, const FeatureFrontend& frontend, Map* map,
                                           MappingLink* mapping, std::shared_ptr<const Vocabulary> vocabulary) {
  if (!config.loop.enabled) return nullptr;
  if (!vocabulary && config.loop.vocabulary.empty()) {
    spdlog::warn(
        "loop: loop.enabled is true but no loop.vocabulary is given: running without loop closure (see "
        "docs/vocabulary.md for how to train or convert one)");
    return nullptr;
  }
  if (!vocabulary) vocabulary = std::make_shared<const Vocabulary>(load_vocabulary(config.loop.vocabulary));
  spdlog::info("loop: vocabulary {} (k {}, L {}, {} words)",
               config.loop.vocabulary.empty() ? std::string("given by the caller") : config.loop.vocabulary,
               vocabulary->branching(),
               vocabulary->levels(), vocabulary->num_words());
  const LoopCloserOptions options = loop_closer_options(config, setup, *rig, deterministic);
  auto closer = std::make_unique<LoopCloser>(map, std::move(vocabulary), frontend, std::move(rig), options);
  return std::unique_ptr<LoopLink>(new LoopLink(std::move(closer), mapping, !deterministic));
}

LoopLink::LoopLink(std::unique_ptr<LoopCloser> closer, MappingLink* mapping, bool realtime)
    : closer_(std::move(closer)), mapping_(mapping), vocabulary_(closer_->vocabulary()) {
  if (mapping_ == nullptr) throw Error("loop link: null mapping link");
  if (realtime) thread_ = std::thread([this] { worker(); });
}

LoopLink::~LoopLink() { stop(); }

void LoopLink::step(const std::string& what, const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    spdlog::warn("loop: {} skipped: {}", what, e.what());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_ = closer_->stats();
  vocabulary_ = closer_->vocabulary();  // another one only after an adaptation swapped it
}

void LoopLink::process(KeyFrameId id, bool beside_mapping) {
  // Beside a mapping thread, only the correction pauses local mapping (it must not race a local
  // BA's write-back); the place query and verification read the map under its lock.
  WriteBackGuard guard;
  if (beside_mapping) guard = [this](const std::function<void()>& fn) { mapping_->run_exclusive(fn); };
  step("keyframe " + std::to_string(id), [&] { closer_->process_keyframe(id, mapping_->imu_initialized(), guard); });
}

void LoopLink::run_pending_global_ba() {
  if (!closer_->global_ba_pending()) return;
  step("global BA", [&] {
    closer_->run_pending_global_ba([this](const std::function<void()>& write_back) { mapping_->run_exclusive(write_back); });
  });
}

void LoopLink::adapt(bool force) {
  step("vocabulary adaptation", [&] { closer_->adapt_vocabulary_if_due(force); });
}

void LoopLink::adapt_now() {
  wait_until_idle();
  std::unique_lock<std::mutex> lock(mutex_);
  // After stop() (System::adapt_vocabulary_to_map runs after finish()): no other thread uses
  // the closer; busy_ keeps wait_until_idle callers waiting for the retraining.
  busy_ = true;
  lock.unlock();
  adapt(true);
  lock.lock();
  busy_ = false;
  idle_cv_.notify_all();
}

std::shared_ptr<const Vocabulary> LoopLink::vocabulary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return vocabulary_;
}

void LoopLink::on_keyframe(KeyFrameId id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (thread_.joinable()) {
      queue_.push_back(id);
      queue_cv_.notify_one();
      return;
    }
  }
  process(id, false);
  adapt(false);  // inline too: deterministic runs stay reproducible
}

void LoopLink::worker() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    queue_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) break;  // stopping
    const KeyFrameId id = queue_.front();
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    mapping_->wait_until_mapped(id);
    process(id, true);
    // The global BA after a loop runs beside local mapping; only its write-back pauses it.
    run_pending_global_ba();
    // Training does not pause local mapping; the swap takes the map's mutex.
    adapt(false);
    lock.lock();
    busy_ = false;
    idle_cv_.notify_all();
  }
}

void LoopLink::wait_until_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
}

void LoopLink::switch_map(Map* map) {
  wait_until_idle();
  closer_->switch_map(map);
}

void LoopLink::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!thread_.joinable()) return;
    stopping_ = true;
    queue_cv_.notify_all();
  }
  thread_.join();
}

LoopClosingStats LoopLink::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace geoflow
