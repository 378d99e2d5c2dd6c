// The tracker's prediction, motion-only BA, Stage 2 and keyframe-decision steps (process() in
// tracker.cpp runs them in order on a TrackerFrameContext).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "backend/motion_only_ba.h"
#include "common/error.h"
#include "depth/depth_sampling.h"
#include "imu/imu_propagation.h"
#include "tracking/motion_model.h"
#include "tracking/stage1_tracker.h"
#include "tracking/stage2_tracker.h"
#include "tracking/tracker.h"
#include "tracking/tracker_work.h"

namespace geoflow {

Eigen::Matrix3d Tracker::camera_rotation(std::size_t k, const SE3& T_w_a, const SE3& T_w_b) const {
  return ((T_w_a * rig_.T_b_c(k)).inverse() * (T_w_b * rig_.T_b_c(k))).rotation();
}

float Tracker::depth_at(const cv::Mat& depth, std::size_t k, const Eigen::Matrix3d& R_depth_image,
                        const Eigen::Vector2f& uv) const {
  return sample_valid_depth(depth, rig_.model(k), R_depth_image, uv, options_.depth_validity);
}

std::vector<Eigen::Matrix3d> Tracker::depth_rotations(const MultiFrame& input, const SE3& T_w_b) const {
  std::vector<Eigen::Matrix3d> R(rig_.size(), Eigen::Matrix3d::Identity());
  if (!has_last_ || input.depth_t_ns.size() != rig_.size() || input.t_ns <= last_.t_ns) return R;
  const double dt = 1e-9 * static_cast<double>(input.t_ns - last_.t_ns);
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    const int64_t t_image = k < input.camera_t_ns.size() ? input.camera_t_ns[k] : input.t_ns;
    R[k] = depth_image_rotation(camera_rotation(k, T_w_b, last_.T_w_b), dt,
                                1e-9 * static_cast<double>(input.depth_t_ns[k] - t_image));
  }
  return R;
}

void Tracker::predict(const MultiFrame& input, TrackerFrameContext* ctx) {
  TrackerFrameContext& c = *ctx;
  if (c.mapped) c.map_changed = sync_with_map(&c.local);
  c.imu_available = options_.use_imu && !c.first && imu_covers(last_.t_ns, input.t_ns);
  if (c.mapped) extend_imu_from_keyframe(input.t_ns);
  c.pred = NavState{last_.T_w_b, last_.v_w};
  c.bias = last_.bias;
  const Eigen::Vector3d g_w(0.0, 0.0, -options_.gravity_magnitude);
  if (!c.first && c.mapped && imu_initialized_ && c.imu_available) {
    try {
      // After a map change (or without a prior from the last frame) predict from the reference
      // keyframe, whose state the mapper keeps; otherwise from the last frame.
      if ((c.map_changed || imu_just_initialized_ || !last_information_) &&
          reference_.id != kNoKeyFrame && imu_from_keyframe_ &&
          imu_covers(reference_.t_ns, input.t_ns)) {
        c.bias = reference_.bias;
        c.pred = propagate_imu(NavState{reference_.T_w_b, reference_.v_w}, reference_.t_ns, c.bias,
                               imu_buffer_, input.t_ns, g_w);
        c.against_keyframe = true;
      } else {
        c.pred = propagate_imu(NavState{last_.T_w_b, last_.v_w}, last_.t_ns, c.bias, imu_buffer_,
                               input.t_ns, g_w);
      }
      c.imu_prediction = true;
    } catch (const Error&) {
      c.imu_prediction = c.against_keyframe = false;
      c.bias = last_.bias;
      c.pred = NavState{last_.T_w_b, last_.v_w};
    }
  }
  if (!c.first && !c.imu_prediction) {
    SE3 T = before_last_ ? constant_velocity_prediction(before_last_->second, before_last_->first,
                                                        last_.T_w_b, last_.t_ns, input.t_ns)
                         : last_.T_w_b;
    if (c.imu_available) {
      try {
        T = SE3(
            last_.T_w_b.rotation() * gyro_rotation(imu_buffer_, last_.t_ns, input.t_ns, c.bias.b_g),
            T.translation());
      } catch (const Error&) {
        // keep the constant-velocity rotation
      }
    }
    c.pred.T_w_b = T;
    if (before_last_) {
      c.pred.v_w = constant_velocity_estimate(before_last_->second, before_last_->first,
                                              last_.T_w_b, last_.t_ns);
    }
  }
  c.rotation_known = !c.first && (c.imu_available || c.mapped);
  c.estimate = c.pred;
  c.estimate_bias = c.bias;
}

void Tracker::run_motion_ba(const MultiFrame& input, TrackerFrameContext* ctx,
                            std::vector<TrackerCameraWork>* work, TrackingResult* result) {
  TrackerFrameContext& c = *ctx;
  if (!c.mapped) return;
  const std::size_t nc = rig_.size();
  MotionOnlyBaProblem problem;
  problem.rig = &rig_;
  problem.frame.t_ns = input.t_ns;
  problem.frame.T_w_b = c.pred.T_w_b;
  problem.frame.v_w = c.pred.v_w;
  problem.frame.bias = c.bias;
  std::vector<std::pair<int, int>> where;  // (camera, index) of each observation
  const std::vector<Eigen::Matrix3d> R_depth = depth_rotations(input, c.pred.T_w_b);
  for (std::size_t k = 0; k < nc; ++k) {
    const TrackerCameraWork& w = (*work)[k];
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w.point_ids[i] == kNoMapPoint) continue;
      const LocalMapPoint* p = c.local.find(w.point_ids[i]);
      if (p == nullptr) continue;
      MotionOnlyObservation o;
      o.camera = static_cast<int>(k);
      o.P_w = p->P_w;
      o.uv = w.keypoints[i].uv.cast<double>();
      o.octave = std::max(0, w.keypoints[i].octave);
      o.depth = input.depth.size() == nc ? depth_at(input.depth[k], k, R_depth[k], w.keypoints[i].uv) : 0.0;
      problem.observations.push_back(o);
      where.emplace_back(static_cast<int>(k), static_cast<int>(i));
    }
  }
  const bool with_imu = c.imu_prediction && (!c.against_keyframe || imu_from_keyframe_.has_value());
  if (with_imu) {
    BaKeyframe previous;
    if (c.against_keyframe) {
      // ORB-SLAM3's tracking against the last keyframe: its state is held fixed.
      previous.t_ns = reference_.t_ns;
      previous.T_w_b = reference_.T_w_b;
      previous.v_w = reference_.v_w;
      previous.bias = reference_.bias;
      problem.imu = *imu_from_keyframe_;
    } else {
      // Against the last frame, under the prior its own BA left (when there is one).
      previous.t_ns = last_.t_ns;
      previous.T_w_b = last_.T_w_b;
      previous.v_w = last_.v_w;
      previous.bias = last_.bias;
      PreintegratedImu imu(last_.bias, noise_);
      imu.add_samples(imu_buffer_, last_.t_ns, input.t_ns);
      problem.imu = imu;
      if (last_information_ && last_information_->rows() == 15) {
        problem.previous_prior_information = Eigen::Matrix<double, 15, 15>(*last_information_);
      }
    }
    problem.previous = previous;
  }
  if (with_imu || problem.observations.size() >= 3) {
    MotionOnlyBaReport report;
    bool solved = true;
    try {
      report = motion_only_bundle_adjustment(&problem, motion_ba_options(options_, scale_factor_));
    } catch (const Error&) {
      solved = false;  // keep the prediction; the frame counts as unsupported
    }
    if (solved) {
      for (std::size_t j = 0; j < where.size(); ++j) {
        if (!report.outlier[j]) continue;
        TrackerCameraWork& w = (*work)[where[j].first];
        const std::size_t i = static_cast<std::size_t>(where[j].second);
        if (w.track_ids[i] >= 0) dropped_links_[w.track_ids[i]] = w.point_ids[i];
        w.point_ids[i] = kNoMapPoint;
        ++result->cameras[where[j].first].ba_outliers;
      }
      result->map_inliers = report.num_inliers;
      result->motion_ba_iterations = report.iterations;
      c.good = report.num_inliers >= options_.min_tracked_total;
      if (c.good || with_imu) {
        c.estimate.T_w_b = problem.frame.T_w_b;
        c.estimate.v_w = problem.frame.v_w;
        c.estimate_bias = problem.frame.bias;
      }
      last_information_.reset();
      if (with_imu && report.information.rows() == 15) last_information_ = report.information;
    }
  }
  if (!with_imu) {
    if (!c.good) {
      // Too little map support for a visual pose: the links found at the predicted pose are
      // not trusted either, and the pose coasts on the prediction.
      for (TrackerCameraWork& w : *work)
        std::fill(w.point_ids.begin(), w.point_ids.end(), kNoMapPoint);
      result->map_inliers = 0;
      c.estimate = c.pred;
    } else {
      c.estimate.v_w = (c.estimate.T_w_b.translation() - last_.T_w_b.translation()) /
                       (1e-9 * static_cast<double>(input.t_ns - last_.t_ns));
    }
  }
  result->used_imu = with_imu;
}

void Tracker::run_stage2(const MultiFrame& input, const TrackerFrameContext& ctx,
                         std::vector<TrackerCameraWork>* work, TrackingResult* result) const {
  if (ctx.first) return;
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    TrackerCameraWork& w = (*work)[k];
    std::vector<int> idx;
    std::vector<Eigen::Vector2f> a, b;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w.prev_index[i] < 0 || w.point_ids[i] != kNoMapPoint) continue;
      idx.push_back(static_cast<int>(i));
      a.push_back(last_.cameras[k].keypoints[w.prev_index[i]].uv);
      b.push_back(w.keypoints[i].uv);
    }
    std::optional<Eigen::Matrix3d> R_prev_cur;
    if (ctx.rotation_known) R_prev_cur = camera_rotation(k, last_.T_w_b, ctx.estimate.T_w_b);
    const Stage2Result s2 = check_tracks_2d(rig_.model(k), a, b, R_prev_cur, options_,
                                            mix_seed(options_.seed, input.index, k));
    std::vector<uint8_t> keep(w.size(), 1);
    for (std::size_t j = 0; j < idx.size(); ++j) {
      if (!s2.inlier[j]) {
        keep[idx[j]] = 0;
        ++result->cameras[k].stage2_outliers;
      } else if (!s2.checked) {
        w.inlier[idx[j]] = false;  // kept, but nothing verified it
      }
    }
    TrackerCameraWork kept;
    kept.visible = std::move(w.visible);
    kept.reanchor = std::move(w.reanchor);
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (!keep[i]) continue;
      kept.add(w.keypoints[i], w.track_ids[i], w.point_ids[i], w.prev_index[i],
               w.prediction_error[i]);
      kept.inlier.back() = w.inlier[i];
    }
    kept.detections = std::move(w.detections);
    w = std::move(kept);
  }
}

KeyframeDecision Tracker::keyframe_decision(const Frame& frame, int map_inliers) const {
  const std::size_t nc = rig_.size();
  KeyframePolicyInput in;
  in.frames_since_keyframe = frames_since_keyframe_;
  in.seconds_since_keyframe =
      1e-9 * static_cast<double>(frame.t_ns - std::max(reference_.t_ns, last_keyframe_request_ns_));
  in.tracked_map_points = map_inliers;
  in.reference_map_points = reference_.map_points;
  in.camera_tracks_at_keyframe = reference_.camera_tracks;
  in.camera_tracks_surviving.assign(nc, 0);
  double parallax_sum = 0.0;
  int parallax_count = 0;
  for (std::size_t k = 0; k < nc && k < reference_.track_uv.size(); ++k) {
    std::vector<Eigen::Vector2f> uv_kf, uv_cur;
    const FrameCamera& c = frame.cameras[k];
    for (std::size_t i = 0; i < c.size(); ++i) {
      const auto it = reference_.track_uv[k].find(c.track_ids[i]);
      if (it == reference_.track_uv[k].end()) continue;
      uv_kf.push_back(it->second);
      uv_cur.push_back(c.keypoints[i].uv);
    }
    in.camera_tracks_surviving[k] = static_cast<int>(uv_kf.size());
    int used = 0;
    const double m = mean_rotation_compensated_parallax(
        rig_.model(k), camera_rotation(k, frame.T_w_b, reference_.T_w_b), uv_kf, uv_cur, &used);
    parallax_sum += m * used;
    parallax_count += used;
  }
  in.mean_parallax_px = parallax_count > 0 ? parallax_sum / parallax_count : 0.0;
  return decide_keyframe(in, options_.keyframe);
}

}  // namespace geoflow
