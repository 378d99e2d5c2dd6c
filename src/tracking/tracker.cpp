#include "tracking/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/error.h"
#include "tracking/stage1_tracker.h"
#include "tracking/stage2_tracker.h"
#include "tracking/tracker_work.h"

namespace geoflow {
namespace {

using Clock = std::chrono::steady_clock;

double thread_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Wall and calling-thread CPU time since construction, added to a stage's two counters.
class StageTimer {
 public:
  StageTimer() : wall_(Clock::now()), cpu_(thread_cpu_ms()) {}
  void add_to(double* wall_ms, double* cpu_ms) {
    *wall_ms += std::chrono::duration<double, std::milli>(Clock::now() - wall_).count();
    *cpu_ms += thread_cpu_ms() - cpu_;
    wall_ = Clock::now();
    cpu_ = thread_cpu_ms();
  }

 private:
  Clock::time_point wall_;
  double cpu_;
};

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr int64_t kNotInitializedImuKeepNs = 10'000'000'000;  // initializer keyframes may be older
constexpr std::size_t kPoseHistory = 64;

}  // namespace

std::vector<cv::Mat> Tracker::gray_images(const MultiFrame& input) const {
  if (input.images.size() != rig_.size()) {
    throw Error("tracker: multi-frame " + std::to_string(input.index) + " has " +
                std::to_string(input.images.size()) + " images for a rig of " +
                std::to_string(rig_.size()) + " cameras");
  }
  std::vector<cv::Mat> gray(rig_.size());
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    const cv::Mat& im = input.images[k];
    if (im.empty()) throw Error("tracker: camera " + std::to_string(k) + " image is empty");
    if (im.type() == CV_8UC1) {
      gray[k] = im;
    } else if (im.type() == CV_8UC3) {
      cv::cvtColor(im, gray[k], cv::COLOR_BGR2GRAY);
    } else if (im.type() == CV_8UC4) {
      cv::cvtColor(im, gray[k], cv::COLOR_BGRA2GRAY);
    } else {
      throw Error("tracker: camera " + std::to_string(k) + " image is not 8-bit gray or colour");
    }
  }
  return gray;
}

TrackingResult Tracker::process(const MultiFrame& input) {
  StageTimer t_begin;
  const std::size_t nc = rig_.size();
  const std::vector<cv::Mat> images = gray_images(input);
  if (has_last_ && input.t_ns <= last_.t_ns) {
    throw Error("tracker: frame time " + std::to_string(input.t_ns) + " ns does not follow " +
                std::to_string(last_.t_ns) + " ns");
  }
  if (options_.use_imu) append_imu(input.imu);

  TrackingResult result;
  result.cameras.assign(nc, CameraTrackingStats());
  std::vector<TrackerCameraWork> work(nc);

  StageTimer t0;
  for_each_camera([&](std::size_t k) { trackers_[k].add_image(images[k]); });
  t0.add_to(&result.timings.flow_ms, &result.timings.cpu.flow_ms);

  // ---- Prediction and the map snapshot (stage 1).
  t0 = StageTimer();
  TrackerFrameContext ctx;
  ctx.first = !has_last_;
  ctx.mapped = !ctx.first && (state_ == TrackingState::kTracking || state_ == TrackingState::kLost);
  ctx.lost = state_ == TrackingState::kLost;
  predict(input, &ctx);
  const bool first = ctx.first, mapped = ctx.mapped, lost = ctx.lost;
  const LocalMap& local = ctx.local;
  const NavState& pred = ctx.pred;

  // Flow seeds: map points at their projections, the rest turned by the predicted rotation.
  if (!first) {
    for (std::size_t k = 0; k < nc; ++k) {
      TrackerCameraWork& w = work[k];
      const FrameCamera& pc = last_.cameras[k];
      w.prev_uv.resize(pc.size());
      for (std::size_t i = 0; i < pc.size(); ++i) w.prev_uv[i] = pc.keypoints[i].uv;
      w.fallback = ctx.rotation_known
                       ? rotation_compensated_seeds(
                             rig_.model(k), camera_rotation(k, pred.T_w_b, last_.T_w_b), w.prev_uv)
                       : w.prev_uv;
      if (mapped) {
        guided_flow_seeds(rig_, k, pred.T_w_b, local, pc.point_ids, w.fallback, &w.seeds, &w.guided,
                          &w.predicted);
      } else {
        w.seeds = w.fallback;
        w.guided.assign(w.fallback.size(), 0);
        w.predicted.assign(w.fallback.size(), Eigen::Vector2f::Zero());
      }
    }
  }
  t0.add_to(&result.timings.stage1_ms, &result.timings.cpu.stage1_ms);

  // ---- Flow of every previous track.
  t0 = StageTimer();
  if (!first) {
    for_each_camera([&](std::size_t k) {
      // Map-point projections, and bearings turned by the gyroscope (a few pixels of unknown
      // translation left), start close enough for the flow on few pyramid levels.
      const std::vector<uint8_t> close =
          ctx.imu_available ? std::vector<uint8_t>(work[k].seeds.size(), 1) : work[k].guided;
      TrackerCameraWork& w = work[k];
      trackers_[k].track(w.prev_uv, w.seeds, &w.flowed_uv, &w.ok, close);
      // A guided track whose flow failed at its map point's projection (a wrong point, or a
      // prediction far off) gets a second chance as a 2D track from its unguided seed.
      w.guide_failed.assign(w.prev_uv.size(), 0);
      std::vector<int> retry;
      std::vector<Eigen::Vector2f> from, seeds, to;
      for (std::size_t i = 0; i < w.prev_uv.size(); ++i) {
        if (!w.guided[i] || w.ok[i]) continue;
        retry.push_back(static_cast<int>(i));
        from.push_back(w.prev_uv[i]);
        seeds.push_back(w.fallback[i]);
      }
      if (retry.empty()) return;
      std::vector<uint8_t> ok;
      trackers_[k].track(from, seeds, &to, &ok,
                         std::vector<uint8_t>(retry.size(), ctx.imu_available ? 1 : 0));
      for (std::size_t j = 0; j < retry.size(); ++j) {
        const int i = retry[j];
        w.guide_failed[i] = 1;
        w.guided[i] = 0;
        w.ok[i] = ok[j];
        w.flowed_uv[i] = to[j];
      }
    });
  }
  // A prediction the flow contradicts is replaced by the flow's own pose.
  if (mapped && !first)
    result.repredicted = repredict_from_flow(&ctx, &work, mix_seed(options_.seed, input.index, 999));
  // Map-point tracks aligned to their anchor patches (bounded error instead of flow drift).
  if (mapped) refine_against_anchors(ctx, &work, &result);
  t0.add_to(&result.timings.flow_ms, &result.timings.cpu.flow_ms);

  // ---- Stage 1: bounded search of the guided tracks.
  t0 = StageTimer();
  for (std::size_t k = 0; k < nc && !first; ++k) {
    TrackerCameraWork& w = work[k];
    const FrameCamera& pc = last_.cameras[k];
    for (std::size_t i = 0; i < pc.size(); ++i) {
      if (!w.ok[i]) continue;
      Keypoint kp = pc.keypoints[i];
      kp.uv = w.flowed_uv[i];
      MapPointId pid = mapped ? pc.point_ids[i] : kNoMapPoint;
      float err = 0.0f;
      if (pid != kNoMapPoint) {
        if (w.guide_failed[i]) {
          pid = kNoMapPoint;
          ++result.cameras[k].stage1_rejected;
          dropped_links_[pc.track_ids[i]] = pc.point_ids[i];
        } else if (!w.guided[i]) {
          // The point left the local map or its projection left the image: dropped, and not
          // taken back from the keyframe while the track lives.
          dropped_links_[pc.track_ids[i]] = pid;
          pid = kNoMapPoint;
        } else if (!within_search_radius(
                       kp.uv, w.predicted[i],
                       lost ? options_.lost_search_radius_px : options_.search_radius_px)) {
          pid = kNoMapPoint;
          ++result.cameras[k].stage1_rejected;
          dropped_links_[pc.track_ids[i]] = pc.point_ids[i];
        } else {
          err = (kp.uv - w.predicted[i]).norm();
          w.visible.push_back(pc.point_ids[i]);
        }
      }
      w.add(kp, pc.track_ids[i], pid, static_cast<int>(i), err);
    }
    result.cameras[k].flowed = static_cast<int>(w.size());
  }
  t0.add_to(&result.timings.stage1_ms, &result.timings.cpu.stage1_ms);

  // ---- Detection where a camera runs short of tracks (always while lost, to find the map).
  t0 = StageTimer();
  const int detect_below =
      static_cast<int>(std::ceil(options_.detect_below_ratio * options_.max_tracks_per_camera));
  const int reattach_below =
      static_cast<int>(std::ceil(options_.reattach_below_ratio * options_.max_tracks_per_camera));
  std::vector<uint8_t> detect(nc, 0);
  for (std::size_t k = 0; k < nc; ++k) {
    const int linked = static_cast<int>(
        std::count_if(work[k].point_ids.begin(), work[k].point_ids.end(), [](MapPointId p) { return p != kNoMapPoint; }));
    const bool starved = mapped && linked < reattach_below;
    detect[k] = first || lost || starved || static_cast<int>(work[k].size()) < detect_below ? 1 : 0;
    result.cameras[k].ran_detection = detect[k] != 0;
  }
  for_each_camera([&](std::size_t k) {
    if (detect[k]) trackers_[k].detect(frontend_, work[k].positions(), &work[k].detections);
  });
  for (std::size_t k = 0; k < nc; ++k) {
    if (detect[k] && work[k].detections.scale_factor > 0.0f)
      scale_factor_ = work[k].detections.scale_factor;
  }
  t0.add_to(&result.timings.extraction_ms, &result.timings.cpu.extraction_ms);

  // ---- Stage 1: re-attach local-map points to fresh detections; new tracks from the rest.
  t0 = StageTimer();
  const double max_descriptor_distance = frontend_.descriptor_kind() == DescriptorKind::kBinary256
                                             ? static_cast<double>(options_.descriptor_max_distance)
                                             : frontend_.distance_thresholds().loose;
  for (std::size_t k = 0; k < nc; ++k) {
    TrackerCameraWork& w = work[k];
    if (!detect[k]) continue;
    const FeatureSet& det = w.detections;
    std::vector<uint8_t> used(det.size(), 0);
    if (mapped) {
      std::vector<MapPointId> tracked;
      for (MapPointId pid : w.point_ids) {
        if (pid != kNoMapPoint) tracked.push_back(pid);
      }
      std::sort(tracked.begin(), tracked.end());
      const std::vector<ProjectedPoint> projected =
          project_local_points(rig_, k, pred.T_w_b, local, tracked, trackers_[k].valid_mask());
      for (const ProjectedPoint& p : projected)
        w.visible.push_back(local.points()[p.local_index].id);
      const double radius =
          lost ? options_.lost_search_radius_px : options_.descriptor_search_radius_px;
      for (const auto& [q, d] :
           reattach_by_descriptor(frontend_, local, projected, det, radius, max_descriptor_distance,
                                  options_.descriptor_ratio)) {
        const ProjectedPoint& p = projected[q];
        w.add(det.keypoints[d], -1, local.points()[p.local_index].id, -1,
              (det.keypoints[d].uv - p.uv).norm());
        used[d] = 1;
        ++result.cameras[k].reattached;
      }
    }
    std::vector<Keypoint> candidates;
    std::vector<int> candidate_index;
    for (std::size_t d = 0; d < det.size(); ++d) {
      if (used[d]) continue;
      candidates.push_back(det.keypoints[d]);
      candidate_index.push_back(static_cast<int>(d));
    }
    const int room = options_.max_tracks_per_camera - static_cast<int>(w.size());
    const CameraModel& model = rig_.model(k);
    for (int c : select_spread_keypoints(candidates, w.positions(), options_.min_track_distance_px,
                                         room, model.width(), model.height())) {
      w.add(det.keypoints[candidate_index[c]], -1, kNoMapPoint, -1, 0.0f);
      ++result.cameras[k].detected;
    }
  }

  // ---- Stage 1: cross-view epipolar check of map points seen by two or more cameras.
  if (mapped && nc > 1) {
    std::vector<CrossViewObservation> obs;
    for (std::size_t k = 0; k < nc; ++k) {
      const TrackerCameraWork& w = work[k];
      for (std::size_t i = 0; i < w.size(); ++i) {
        if (w.point_ids[i] == kNoMapPoint) continue;
        obs.push_back({w.point_ids[i], static_cast<int>(k), static_cast<int>(i),
                       w.keypoints[i].uv.cast<double>(), w.prediction_error[i]});
      }
    }
    for (int r :
         cross_view_epipolar_check(rig_, obs, options_.epipolar_threshold_deg * kDegToRad)) {
      TrackerCameraWork& w = work[obs[r].camera];
      if (w.track_ids[obs[r].index] >= 0) dropped_links_[w.track_ids[obs[r].index]] = obs[r].point;
      w.point_ids[obs[r].index] = kNoMapPoint;
      ++result.cameras[obs[r].camera].epipolar_rejected;
    }
  }
  t0.add_to(&result.timings.stage1_ms, &result.timings.cpu.stage1_ms);

  // ---- Motion-only BA on the body state, all cameras pooled; Stage 2 per camera.
  t0 = StageTimer();
  run_motion_ba(input, &ctx, &work, &result);
  t0.add_to(&result.timings.motion_ba_ms, &result.timings.cpu.motion_ba_ms);
  if (mapped && !ctx.good) {
    recover_tracking(input, &ctx, &work, &result);
    t0.add_to(&result.timings.recovery_ms, &result.timings.cpu.recovery_ms);
  }
  run_stage2(input, ctx, &work, &result);
  t0.add_to(&result.timings.stage2_ms, &result.timings.cpu.stage2_ms);

  // ---- Track ids of new tracks, in camera order.
  for (TrackerCameraWork& w : work) {
    for (int64_t& id : w.track_ids) {
      if (id < 0) id = next_track_id_++;
    }
  }

  // ---- Map statistics (ORB-SLAM's visible / found counts for point culling).
  if (mapped) {
    std::vector<MapPointId> visible, found;
    for (const TrackerCameraWork& w : work) {
      visible.insert(visible.end(), w.visible.begin(), w.visible.end());
      for (MapPointId pid : w.point_ids) {
        if (pid != kNoMapPoint) found.push_back(pid);
      }
    }
    for (std::vector<MapPointId>* v : {&visible, &found}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    for (MapPointId pid : visible) {
      if (MapPoint* p = map_->point(pid); p != nullptr && !p->bad) ++p->visible;
    }
    for (MapPointId pid : found) {
      if (MapPoint* p = map_->point(pid); p != nullptr && !p->bad) ++p->found;
    }
  }

  // ---- State machine.
  if (mapped) {
    if (ctx.good) {
      state_ = TrackingState::kTracking;
    } else if (state_ == TrackingState::kTracking) {
      state_ = TrackingState::kLost;
      lost_since_ns_ = input.t_ns;
    } else if (1e-9 * static_cast<double>(input.t_ns - lost_since_ns_) > options_.max_coast_s) {
      state_ = TrackingState::kNeedsNewMap;
    }
  }

  // ---- The output frame.
  Frame& frame = result.frame;
  frame.index = input.index;
  frame.t_ns = input.t_ns;
  frame.T_w_b = first ? SE3() : ctx.estimate.T_w_b;
  frame.v_w = first ? Eigen::Vector3d::Zero() : ctx.estimate.v_w;
  frame.bias = first ? ImuBias() : ctx.estimate_bias;
  frame.reference_keyframe = mapped ? reference_.id : kNoKeyFrame;
  if (mapped && imu_from_keyframe_ && imu_from_keyframe_->dt() > 0.0)
    frame.imu_from_keyframe = imu_from_keyframe_;
  frame.cameras.resize(nc);
  const std::vector<Eigen::Matrix3d> R_depth = depth_rotations(input, frame.T_w_b);
  for (std::size_t k = 0; k < nc; ++k) {
    TrackerCameraWork& w = work[k];
    FrameCamera& c = frame.cameras[k];
    c.keypoints = std::move(w.keypoints);
    c.track_ids = std::move(w.track_ids);
    c.point_ids = std::move(w.point_ids);
    c.inlier = std::move(w.inlier);
    c.image = images[k];
    c.depth.assign(c.keypoints.size(), 0.0f);
    if (input.depth.size() == nc) {
      c.depth_image = input.depth[k];
      c.R_depth_image = R_depth[k];
      for (std::size_t i = 0; i < c.size(); ++i)
        c.depth[i] = depth_at(input.depth[k], k, R_depth[k], c.keypoints[i].uv);
    }
    CameraTrackingStats& s = result.cameras[k];
    s.tracks = static_cast<int>(c.size());
    s.map_points = static_cast<int>(std::count_if(c.point_ids.begin(), c.point_ids.end(),
                                                  [](MapPointId p) { return p != kNoMapPoint; }));
    s.lost = s.tracks < options_.min_tracked_per_camera;
  }

  // ---- Keyframe decision.
  ++frames_since_keyframe_;
  if (mapped && state_ == TrackingState::kTracking && reference_.id != kNoKeyFrame) {
    result.keyframe = keyframe_decision(frame, result.map_inliers);
    if (result.keyframe.make) {
      last_keyframe_request_ns_ = input.t_ns;
      frames_since_keyframe_ = 0;
    }
  }

  // ---- Hand the frame to the initializer until it builds the map.
  if (state_ == TrackingState::kNotInitialized && initializer_ != nullptr) {
    Frame attempt = frame;
    bool imu_init = false;
    if (initializer_->initialize(input, &attempt, map_, &imu_init)) {
      for (std::size_t k = 0; k < nc; ++k) {
        if (attempt.cameras.size() != nc ||
            attempt.cameras[k].track_ids != frame.cameras[k].track_ids ||
            attempt.cameras[k].point_ids.size() != frame.cameras[k].size()) {
          throw Error("tracker: the initializer changed the frame's tracks");
        }
      }
      frame = std::move(attempt);
      result.initialized_now = true;
      result.state = TrackingState::kTracking;
      for (std::size_t k = 0; k < nc; ++k) {
        const FrameCamera& c = frame.cameras[k];
        result.cameras[k].map_points = static_cast<int>(std::count_if(
            c.point_ids.begin(), c.point_ids.end(), [](MapPointId p) { return p != kNoMapPoint; }));
      }
    }
    if (result.initialized_now) {
      has_last_ = true;
      adopt_state(frame, imu_init);
      update_anchors(frame, false, work);
      trim_imu_buffer(frame.t_ns - kNotInitializedImuKeepNs);
      t_begin.add_to(&result.timings.total_ms, &result.timings.cpu.total_ms);
      return result;
    }
  }

  // ---- Remember this frame.
  result.state = state_;
  update_anchors(frame, mapped && state_ == TrackingState::kTracking, work);
  if (has_last_) before_last_ = std::make_pair(last_.t_ns, last_.T_w_b);
  last_ = frame;
  has_last_ = true;
  imu_just_initialized_ = imu_just_initialized_ && !mapped;
  pose_history_.emplace_back(frame.t_ns, frame.T_w_b);
  if (pose_history_.size() > kPoseHistory) pose_history_.erase(pose_history_.begin());
  {
    // Forget rejected links of tracks that ended.
    std::unordered_set<int64_t> alive;
    for (const FrameCamera& c : frame.cameras) alive.insert(c.track_ids.begin(), c.track_ids.end());
    for (auto it = dropped_links_.begin(); it != dropped_links_.end();) {
      it = alive.count(it->first) ? std::next(it) : dropped_links_.erase(it);
    }
  }
  const int64_t keep_from = mapped && reference_.id != kNoKeyFrame
                                ? std::min(reference_.t_ns, frame.t_ns)
                                : frame.t_ns - kNotInitializedImuKeepNs;
  trim_imu_buffer(keep_from);
  t_begin.add_to(&result.timings.total_ms, &result.timings.cpu.total_ms);
  return result;
}

}  // namespace geoflow
