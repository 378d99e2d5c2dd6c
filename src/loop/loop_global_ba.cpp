#include "loop/loop_global_ba.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <vector>

#include "backend/bundle_adjustment.h"
#include "common/error.h"

namespace geoflow {

namespace {

// Whole map (window == nullptr) or window BA; see the header.
MapGlobalBaReport adjust(Map* map, const Rig& rig, bool with_imu, const BaOptions& options,
                         const std::vector<KeyFrameId>* window, int max_fixed_keyframes,
                         const WriteBackGuard& guard) {
  const auto start = std::chrono::steady_clock::now();
  MapGlobalBaReport out;
  BaProblem problem;
  problem.rig = &rig;
  std::vector<KeyFrameId> kf_of;
  std::map<KeyFrameId, int> kf_index;
  std::vector<MapPointId> point_of;
  std::map<MapPointId, int> point_index;
  struct Link {
    KeyFrameId kf;
    int camera, keypoint;
    MapPointId point;
  };
  std::vector<Link> links;
  // What exists when the problem is read; anything newer was made while it solved.
  KeyFrameId newest_at_read = kNoKeyFrame;
  MapPointId next_point_at_read = 0;
  {
    std::lock_guard<std::mutex> lock(map->update_mutex());
    newest_at_read = map->newest_keyframe();
    next_point_at_read = map->next_point_id();
    std::vector<KeyFrameId> free;
    std::vector<MapPointId> points;
    std::vector<KeyFrameId> held;  // window: the fixed observers
    if (window == nullptr) {
      free = map->keyframe_ids();
      points = map->point_ids();
    } else {
      for (KeyFrameId k : *window) {
        const KeyFrame* kf = map->keyframe(k);
        if (kf != nullptr && !kf->bad && std::find(free.begin(), free.end(), k) == free.end()) free.push_back(k);
      }
      std::sort(free.begin(), free.end());
      points = map->points_seen_by(free);
      held = map->observers_outside(free, points, static_cast<std::size_t>(max_fixed_keyframes));
    }
    std::vector<KeyFrameId> in_problem = free;
    in_problem.insert(in_problem.end(), held.begin(), held.end());
    std::sort(in_problem.begin(), in_problem.end());  // time order, as the IMU chain
    for (KeyFrameId k : in_problem) {
      const KeyFrame& kf = *map->keyframe(k);
      BaKeyframe b;
      b.t_ns = kf.t_ns;
      b.T_w_b = kf.T_w_b;
      b.v_w = kf.v_w;
      b.bias = kf.bias;
      b.fixed = kf.fixed || !std::binary_search(free.begin(), free.end(), k);
      kf_index[k] = static_cast<int>(problem.keyframes.size());
      problem.keyframes.push_back(b);
      kf_of.push_back(k);
    }
    for (MapPointId pid : points) {
      point_index[pid] = static_cast<int>(problem.points.size());
      BaPoint p;
      p.P_w = map->point(pid)->P_w;
      problem.points.push_back(p);
      point_of.push_back(pid);
    }
    for (KeyFrameId k : kf_of) {
      const KeyFrame& kf = *map->keyframe(k);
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
          o.depth = i < static_cast<int>(cam.depth.size()) ? cam.depth[static_cast<std::size_t>(i)] : 0.0;
          problem.observations.push_back(o);
          links.push_back({k, c, i, it->first});
        }
      }
      if (with_imu && kf.imu_from_previous && kf.previous != kNoKeyFrame) {
        auto from = kf_index.find(kf.previous);
        const int to = kf_index[k];
        const bool both_fixed = from != kf_index.end() && problem.keyframes[static_cast<std::size_t>(from->second)].fixed &&
                                problem.keyframes[static_cast<std::size_t>(to)].fixed;
        if (from != kf_index.end() && !both_fixed) problem.imu_edges.push_back({from->second, to, *kf.imu_from_previous});
      }
    }
  }
  if (problem.observations.empty()) return out;

  std::vector<SE3> solved_from;  // the poses the problem started from
  for (const BaKeyframe& b : problem.keyframes) solved_from.push_back(b.T_w_b);
  out.ba = global_bundle_adjustment(&problem, options);

  const auto write_back = [&] {
    std::lock_guard<std::mutex> lock(map->update_mutex());
    // Corrections of the optimised keyframes, then of those made meanwhile (predecessor chain).
    std::map<KeyFrameId, SE3> correction;
    for (std::size_t i = 0; i < kf_of.size(); ++i) {
      if (!problem.keyframes[i].fixed) correction[kf_of[i]] = problem.keyframes[i].T_w_b * solved_from[i].inverse();
    }
    for (KeyFrameId k : map->keyframe_ids()) {  // ascending ids: a predecessor comes first
      if (k <= newest_at_read) continue;
      KeyFrame* kf = map->keyframe(k);
      if (kf == nullptr || kf->bad || kf->fixed) continue;
      const KeyFrame* p = kf->previous != kNoKeyFrame ? map->keyframe(kf->previous) : nullptr;
      while (p != nullptr && correction.count(p->id) == 0 && p->id > newest_at_read && p->previous != kNoKeyFrame) {
        p = map->keyframe(p->previous);
      }
      if (p == nullptr || correction.count(p->id) == 0) continue;
      const SE3 c = correction.at(p->id);
      kf->T_w_b = c * kf->T_w_b;
      kf->v_w = c.rotation() * kf->v_w;
      correction[k] = c;
      ++out.propagated_keyframes;
    }
    for (MapPointId pid : map->point_ids()) {
      if (pid < next_point_at_read) continue;
      MapPoint* p = map->point(pid);
      if (p == nullptr || p->bad) continue;
      // Triangulated from its first keyframe's pose of then (an optimised one's pre-solve pose too).
      const auto c = correction.find(p->first_keyframe);
      if (c == correction.end()) continue;
      p->P_w = c->second * p->P_w;
      ++out.propagated_points;
    }
    for (std::size_t i = 0; i < kf_of.size(); ++i) {
      KeyFrame* kf = map->keyframe(kf_of[i]);
      if (kf == nullptr || kf->bad || kf->fixed || problem.keyframes[i].fixed) continue;
      kf->T_w_b = problem.keyframes[i].T_w_b;
      if (with_imu) {
        kf->v_w = problem.keyframes[i].v_w;
        kf->bias = problem.keyframes[i].bias;
      }
    }
    for (const BaImuEdge& e : problem.imu_edges) {
      KeyFrame* to = map->keyframe(kf_of[static_cast<std::size_t>(e.to)]);
      if (to != nullptr && !to->bad && to->previous == kf_of[static_cast<std::size_t>(e.from)]) {
        to->imu_from_previous = e.preintegration;  // re-integrated at the new bias
      }
    }
    for (std::size_t i = 0; i < point_of.size(); ++i) {
      MapPoint* p = map->point(point_of[i]);
      if (p != nullptr && !p->bad) p->P_w = problem.points[i].P_w;
    }
    for (std::size_t o = 0; o < links.size() && o < out.ba.outlier.size(); ++o) {
      if (!out.ba.outlier[o]) continue;
      const Link& l = links[o];
      const KeyFrame* kf = map->keyframe(l.kf);
      if (kf == nullptr || kf->bad) continue;
      if (kf->cameras[static_cast<std::size_t>(l.camera)].point_ids[static_cast<std::size_t>(l.keypoint)] != l.point) {
        continue;
      }
      map->erase_observation(l.point, l.kf, l.camera, l.keypoint);
      ++out.removed_observations;
    }
    for (MapPointId pid : point_of) {
      const MapPoint* p = map->point(pid);
      if (p != nullptr && !p->bad) map->update_point_geometry(pid);
    }
  };
  if (guard) {
    guard(write_back);
  } else {
    write_back();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

MapGlobalBaReport global_bundle_adjust_map(Map* map, const Rig& rig, bool with_imu, const BaOptions& options,
                                           const WriteBackGuard& guard) {
  if (map == nullptr) throw Error("global_bundle_adjust_map: null map");
  return adjust(map, rig, with_imu, options, nullptr, 0, guard);
}

MapGlobalBaReport bundle_adjust_map_window(Map* map, const Rig& rig, bool with_imu, const BaOptions& options,
                                           const std::vector<KeyFrameId>& window, int max_fixed_keyframes,
                                           const WriteBackGuard& guard) {
  if (map == nullptr) throw Error("bundle_adjust_map_window: null map");
  if (max_fixed_keyframes < 0) throw Error("bundle_adjust_map_window: max_fixed_keyframes must be >= 0");
  if (window.empty()) return MapGlobalBaReport();
  return adjust(map, rig, with_imu, options, &window, max_fixed_keyframes, guard);
}

}  // namespace geoflow
