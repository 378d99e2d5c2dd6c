// LocalMapper's bundle adjustments: the local window (covisible keyframes, plus the newest in
// time once the IMU is initialised) or the whole map, built from the Map, solved without the map
// lock, written back, and BA outliers unlinked.
#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <set>

#include "backend/bundle_adjustment.h"
#include "mapping/local_mapper.h"

namespace geoflow {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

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
  // The most-observing ones hold the window in place; more add cost, little information.
  const std::size_t max_fixed = global ? std::numeric_limits<std::size_t>::max()
                                       : static_cast<std::size_t>(std::max(0, options_.max_fixed_keyframes));
  for (KeyFrameId k : map_->observers_outside(std::vector<KeyFrameId>(window_set.begin(), window_set.end()), points,
                                              max_fixed)) {
    problem_set.insert(k);
  }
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
    if (p != nullptr && !p->bad) map_->update_point_geometry(pid);
  }
  if (removed_observations != nullptr) *removed_observations = removed;
  return report;
}

}  // namespace geoflow
