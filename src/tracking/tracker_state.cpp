// Tracker bookkeeping outside the per-frame pipeline: construction, the IMU buffer and the
// keyframe pre-integration, reading the map, and the state transitions the owner triggers.
#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>

#include "common/error.h"
#include "imu/imu_interpolation.h"
#include "tracking/tracker.h"

namespace geoflow {
namespace {

bool same_state(const KeyFrame& kf, const SE3& T, const Eigen::Vector3d& v, const ImuBias& b) {
  return kf.T_w_b.translation() == T.translation() &&
         kf.T_w_b.quaternion().coeffs() == T.quaternion().coeffs() && kf.v_w == v &&
         kf.bias.b_g == b.b_g && kf.bias.b_a == b.b_a;
}

}  // namespace

const char* tracking_state_name(TrackingState state) {
  switch (state) {
    case TrackingState::kNotInitialized:
      return "not-initialized";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kLost:
      return "lost";
    case TrackingState::kNeedsNewMap:
      return "needs-new-map";
  }
  return "unknown";
}

Tracker::Tracker(const Rig& rig, const FeatureFrontend& frontend, const TrackingOptions& options,
                 const ImuNoise& noise, Map* map, TrackerInitializer* initializer)
    : rig_(rig),
      frontend_(frontend),
      options_(options),
      noise_(noise),
      map_(map),
      initializer_(initializer) {
  validate_tracking_options(options_);
  if (map_ == nullptr) throw Error("tracker: null map");
  if (rig_.size() == 0) throw Error("tracker: the rig has no camera");
  trackers_.reserve(rig_.size());
  for (std::size_t k = 0; k < rig_.size(); ++k) trackers_.emplace_back(rig_.model(k), options_);
}

void Tracker::reset() {
  trackers_.clear();
  for (std::size_t k = 0; k < rig_.size(); ++k) trackers_.emplace_back(rig_.model(k), options_);
  state_ = TrackingState::kNotInitialized;
  imu_initialized_ = false;
  imu_just_initialized_ = false;
  has_last_ = false;
  last_ = Frame();
  before_last_.reset();
  pose_history_.clear();
  last_information_.reset();
  imu_buffer_.clear();
  dropped_links_.clear();
  anchors_.clear();
  reference_ = ReferenceInfo();
  imu_from_keyframe_.reset();
  frames_since_keyframe_ = 0;
  last_keyframe_request_ns_ = 0;
  lost_since_ns_ = 0;
  if (initializer_ != nullptr) initializer_->reset();
}

void Tracker::start_new_map(Map* map) {
  if (map == nullptr) throw Error("tracker: null map");
  map_ = map;
  state_ = TrackingState::kNotInitialized;
  imu_initialized_ = false;
  imu_just_initialized_ = false;
  for (FrameCamera& c : last_.cameras)
    std::fill(c.point_ids.begin(), c.point_ids.end(), kNoMapPoint);
  last_.reference_keyframe = kNoKeyFrame;
  last_.imu_from_keyframe.reset();
  reference_ = ReferenceInfo();
  imu_from_keyframe_.reset();
  last_information_.reset();
  before_last_.reset();
  pose_history_.clear();
  dropped_links_.clear();
  forget_anchor_poses();  // another world frame
  if (initializer_ != nullptr) initializer_->reset();
}

void Tracker::set_imu_initialized(bool initialized) {
  if (initialized && !imu_initialized_) imu_just_initialized_ = true;
  imu_initialized_ = initialized;
  last_information_.reset();
}

void Tracker::initialize_from(const Frame& frame, bool imu_initialized) {
  if (!has_last_ || frame.index != last_.index || frame.t_ns != last_.t_ns ||
      frame.cameras.size() != last_.cameras.size()) {
    throw Error("tracker: initialize_from() needs the frame the last process() returned");
  }
  for (std::size_t k = 0; k < frame.cameras.size(); ++k) {
    if (frame.cameras[k].track_ids != last_.cameras[k].track_ids ||
        frame.cameras[k].point_ids.size() != frame.cameras[k].size()) {
      throw Error("tracker: initialize_from(): camera " + std::to_string(k) +
                  " tracks differ from the last frame's");
    }
  }
  adopt_state(frame, imu_initialized);
}

void Tracker::adopt_state(const Frame& frame, bool imu_initialized) {
  last_ = frame;
  for (FrameCamera& c : last_.cameras) {
    if (c.point_ids.size() != c.size()) c.point_ids.resize(c.size(), kNoMapPoint);
  }
  state_ = TrackingState::kTracking;
  imu_initialized_ = imu_initialized;
  imu_just_initialized_ = false;
  before_last_.reset();
  pose_history_.assign(1, {frame.t_ns, frame.T_w_b});
  forget_anchor_poses();  // the state may be in another world frame (relocalization)
  last_information_.reset();
  reference_ = ReferenceInfo();
  imu_from_keyframe_.reset();
  frames_since_keyframe_ = 0;
  last_keyframe_request_ns_ = frame.t_ns;
}

void Tracker::for_each_camera(const std::function<void(std::size_t)>& fn) const {
  const std::size_t n = rig_.size();
  if (options_.threads == 1 || n == 1) {
    for (std::size_t k = 0; k < n; ++k) fn(k);
    return;
  }
  // Cameras are independent and results are merged in camera order afterwards, so the
  // outcome does not depend on scheduling.
  std::vector<std::exception_ptr> errors(n);
  std::vector<std::thread> threads;
  for (std::size_t k = 1; k < n; ++k) {
    threads.emplace_back([&, k]() {
      try {
        fn(k);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    });
  }
  try {
    fn(0);
  } catch (...) {
    errors[0] = std::current_exception();
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

void Tracker::append_imu(const ImuSamples& samples) {
  for (const ImuSample& s : samples) {
    if (!imu_buffer_.empty() && s.t_ns <= imu_buffer_.back().t_ns) continue;  // repeated or old
    imu_buffer_.push_back(s);
  }
}

void Tracker::trim_imu_buffer(int64_t keep_from_ns) {
  // Keep one sample at or before keep_from_ns so interpolation there still works.
  std::size_t first = 0;
  while (first + 1 < imu_buffer_.size() && imu_buffer_[first + 1].t_ns <= keep_from_ns) ++first;
  if (first > 0)
    imu_buffer_.erase(imu_buffer_.begin(),
                      imu_buffer_.begin() + static_cast<std::ptrdiff_t>(first));
}

bool Tracker::imu_covers(int64_t t0, int64_t t1) const {
  if (imu_buffer_.size() < 2 || t1 <= t0) return false;
  return imu_buffer_.front().t_ns <= t0 + kDefaultMaxImuExtrapolationNs &&
         imu_buffer_.back().t_ns >= t1 - kDefaultMaxImuExtrapolationNs;
}

void Tracker::rebuild_imu_from_keyframe() {
  imu_from_keyframe_.reset();
  if (!options_.use_imu || reference_.id == kNoKeyFrame) return;
  imu_from_keyframe_ = PreintegratedImu(reference_.bias, noise_);
  imu_from_keyframe_end_ns_ = reference_.t_ns;
  if (has_last_ && last_.t_ns > reference_.t_ns) {
    if (!imu_covers(reference_.t_ns, last_.t_ns)) {
      imu_from_keyframe_.reset();
      return;
    }
    try {
      imu_from_keyframe_->add_samples(imu_buffer_, reference_.t_ns, last_.t_ns);
      imu_from_keyframe_end_ns_ = last_.t_ns;
    } catch (const Error&) {
      imu_from_keyframe_.reset();
    }
  }
}

void Tracker::extend_imu_from_keyframe(int64_t t_now_ns) {
  if (!imu_from_keyframe_) return;
  if (t_now_ns <= imu_from_keyframe_end_ns_) return;
  if (!imu_covers(imu_from_keyframe_end_ns_, t_now_ns)) {
    imu_from_keyframe_.reset();  // a gap in the IMU: no edge until the next keyframe
    return;
  }
  try {
    imu_from_keyframe_->add_samples(imu_buffer_, imu_from_keyframe_end_ns_, t_now_ns);
    imu_from_keyframe_end_ns_ = t_now_ns;
  } catch (const Error&) {
    imu_from_keyframe_.reset();
  }
}

bool Tracker::sync_with_map(LocalMap* local) {
  std::lock_guard<std::mutex> lock(map_->update_mutex());
  *local = LocalMap();
  const KeyFrameId newest = map_->newest_keyframe();
  if (newest == kNoKeyFrame) {
    reference_ = ReferenceInfo();
    imu_from_keyframe_.reset();
    return false;
  }
  const KeyFrame& kf = *map_->keyframe(newest);
  bool changed = false;
  if (newest != reference_.id) {
    reference_ = ReferenceInfo();
    reference_.id = newest;
    reference_.t_ns = kf.t_ns;
    reference_.map_points = kf.num_associated();
    reference_.track_uv.resize(rig_.size());
    reference_.camera_tracks.assign(rig_.size(), 0);
    for (std::size_t k = 0; k < rig_.size() && k < kf.cameras.size(); ++k) {
      const KeyFrameCamera& c = kf.cameras[k];
      for (std::size_t i = 0; i < c.size() && i < c.track_ids.size(); ++i) {
        if (c.track_ids[i] < 0) continue;
        reference_.track_uv[k].emplace(c.track_ids[i], c.features.keypoints[i].uv);
        ++reference_.camera_tracks[k];
      }
    }
    frames_since_keyframe_ = 0;
    changed = true;
  } else if (!same_state(kf, reference_.T_w_b, reference_.v_w, reference_.bias)) {
    changed = true;
  }
  reference_.T_w_b = kf.T_w_b;
  reference_.v_w = kf.v_w;
  reference_.bias = kf.bias;
  if (changed && has_last_) {
    // Re-anchor: the mapper moved the keyframe (or made it from one of our frames and then
    // optimised it); apply the same world correction to our recent states.
    const auto it =
        std::find_if(pose_history_.begin(), pose_history_.end(),
                     [&](const std::pair<int64_t, SE3>& p) { return p.first == kf.t_ns; });
    if (it != pose_history_.end()) {
      const SE3 C = kf.T_w_b * it->second.inverse();
      last_.T_w_b = C * last_.T_w_b;
      last_.v_w = C.rotation() * last_.v_w;
      if (before_last_) before_last_->second = C * before_last_->second;
      for (auto& p : pose_history_) p.second = C * p.second;
      for (auto& camera : anchors_) {
        for (auto& [id, anchor] : camera) anchor.T_w_c = C * anchor.T_w_c;
      }
    }
  }
  if (changed) rebuild_imu_from_keyframe();

  // Links the mapper made for keypoints of recent keyframes (new triangulations) become links
  // of our tracks with the same ids.
  std::vector<std::unordered_map<int64_t, std::size_t>> by_track(rig_.size());
  for (std::size_t k = 0; k < rig_.size() && k < last_.cameras.size(); ++k) {
    const FrameCamera& c = last_.cameras[k];
    for (std::size_t i = 0; i < c.size(); ++i) by_track[k].emplace(c.track_ids[i], i);
  }
  KeyFrameId id = newest;
  for (int n = 0; n < 3 && id != kNoKeyFrame; ++n) {
    const KeyFrame* f = map_->keyframe(id);
    if (f == nullptr) break;
    for (std::size_t k = 0; k < rig_.size() && k < f->cameras.size() && k < last_.cameras.size();
         ++k) {
      const KeyFrameCamera& c = f->cameras[k];
      for (std::size_t i = 0; i < c.point_ids.size() && i < c.track_ids.size(); ++i) {
        if (c.point_ids[i] == kNoMapPoint || c.track_ids[i] < 0) continue;
        const auto dropped = dropped_links_.find(c.track_ids[i]);
        if (dropped != dropped_links_.end() && dropped->second == c.point_ids[i]) continue;
        const auto it = by_track[k].find(c.track_ids[i]);
        if (it == by_track[k].end()) continue;
        MapPointId& mine = last_.cameras[k].point_ids[it->second];
        if (mine != kNoMapPoint) {
          // A link to a point fused away (or culled) since takes the keyframe's link.
          const MapPoint* held = map_->point(mine);
          if (held != nullptr && !held->bad) continue;
        }
        const MapPoint* p = map_->point(c.point_ids[i]);
        if (p != nullptr && !p->bad) mine = p->id;
      }
    }
    id = f->previous;
  }

  std::vector<MapPointId> linked;
  for (const FrameCamera& c : last_.cameras) {
    for (MapPointId pid : c.point_ids) {
      if (pid != kNoMapPoint) linked.push_back(pid);
    }
  }
  *local = snapshot_local_map(*map_, newest, options_.local_map_keyframes, linked);
  return changed;
}

}  // namespace geoflow
