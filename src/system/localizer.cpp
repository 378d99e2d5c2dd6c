#include "system/localizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "backend/motion_only_ba.h"
#include "common/error.h"
#include "features/valid_mask.h"
#include "imu/imu_propagation.h"

namespace geoflow {
namespace {

nlohmann::json series_json(const Series& s) {
  const SeriesSummary m = s.summary();
  return {{"count", m.count}, {"mean", m.mean}, {"median", m.median}, {"p95", m.p95}, {"max", m.max}};
}

}  // namespace

nlohmann::json to_json(const LocalizationStats& s) {
  nlohmann::json j;
  j["frames"] = s.frames;
  j["frames_localized"] = s.frames_localized;
  j["relocalization_attempts"] = s.relocalization_attempts;
  j["relocalization_successes"] = s.relocalization_successes;
  j["relocalization_success_rate"] = s.success_rate();
  j["tracking_losses"] = s.tracking_losses;
  j["relocalized"] = s.relocalized;
  j["first_relocalization_frame"] = s.first_relocalization_frame;
  j["first_relocalization_sequence_s"] = s.first_relocalization_sequence_s;
  j["first_relocalization_wall_ms"] = s.first_relocalization_wall_ms;
  j["relocalization_attempt_ms"] = series_json(s.attempt_ms);
  j["relocalization_success_ms"] = series_json(s.successful_attempt_ms);
  j["tracking_ms"] = series_json(s.tracking_ms);
  j["frame_ms"] = series_json(s.frame_ms);
  j["inliers"] = series_json(s.inliers);
  j["map_keyframes"] = s.map_keyframes;
  j["map_points"] = s.map_points;
  j["retrieval"] = s.retrieval;
  j["wall_s"] = s.wall_s;
  return j;
}

std::string format_localization_summary(const LocalizationStats& s) {
  char buffer[640];
  if (!s.relocalized) {
    std::snprintf(buffer, sizeof(buffer),
                  "localize: %zu frames, never relocalized (%zu attempts, %.1f ms per attempt), retrieval %s\n",
                  s.frames, s.relocalization_attempts, s.attempt_ms.summary().mean, s.retrieval.c_str());
    return buffer;
  }
  std::snprintf(buffer, sizeof(buffer),
                "localize: %zu of %zu frames localized; first relocalization at frame %zu (%.2f s into the "
                "sequence, %.0f ms wall); relocalization %zu of %zu attempts (%.0f %%), %.1f ms per attempt "
                "(median %.1f); %zu tracking losses; tracking %.1f ms, frame %.1f ms median; retrieval %s\n",
                s.frames_localized, s.frames, s.first_relocalization_frame, s.first_relocalization_sequence_s,
                s.first_relocalization_wall_ms, s.relocalization_successes, s.relocalization_attempts,
                100.0 * s.success_rate(), s.attempt_ms.summary().mean, s.attempt_ms.summary().median,
                s.tracking_losses, s.tracking_ms.summary().median, s.frame_ms.summary().median,
                s.retrieval.c_str());
  return buffer;
}

struct Localizer::Impl {
  const Map& map;
  Rig rig;
  const FeatureFrontend& frontend;
  LocalizerOptions options;
  ImuNoise noise;
  Relocalizer relocalizer;
  std::vector<cv::Mat> masks;
  bool inertial = false;

  bool localized = false;
  bool started = false;
  int64_t first_t_ns = 0;
  int64_t last_t_ns = 0;
  Stopwatch clock;
  SE3 last_pose;
  int64_t last_pose_t_ns = 0;
  std::optional<std::pair<int64_t, SE3>> before_last;  // for the velocity estimate
  KeyFrameId reference = kNoKeyFrame;
  ImuBias bias;
  ImuSamples imu;  // samples after last_pose_t_ns
  // The last frame's velocity and the information of its state ([rho, phi, v, b_g, b_a]) from
  // its IMU motion-only BA: the next frame's IMU factor starts from them.
  std::optional<Eigen::Vector3d> velocity;
  std::optional<Matrix15d> information;

  // The IMU part of a motion-only BA problem from the last frame to t_ns (false when the IMU
  // does not cover it).
  bool imu_problem(int64_t t_ns, MotionOnlyBaProblem* problem) const;
  int frames_since_attempt = 0;
  Trajectory trajectory;
  LocalizationStats stats;

  Impl(const Map& m, const Rig& r, const FeatureFrontend& f, const Vocabulary& v, const LocalizerOptions& o,
       const ImuNoise& n)
      : map(m), rig(r), frontend(f), options(o), noise(n), relocalizer(m, r, f, v, o.relocalization) {}

  SE3 predict(int64_t t_ns, bool* used_imu) const;
  // Guided search of the submap's points from `pose` in windows of `radius` (points already in
  // `matches` and their keypoints are skipped); appends to `matches`.
  void search(const std::vector<FeatureSet>& cameras, const std::vector<MapPointId>& points, const SE3& pose,
              double radius, std::vector<PointMatch>* matches) const;
  // Motion-only BA of `pose` on `matches`; drops the outliers. Returns the inliers.
  // With `imu` (the IMU part of the problem, imu_problem), the state's velocity and bias are
  // estimated too and *state receives them with the information.
  struct ImuEstimate {
    Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
    ImuBias bias;
    Eigen::MatrixXd information;
  };
  int refine(const std::vector<FeatureSet>& cameras, SE3* pose, std::vector<PointMatch>* matches,
             const MotionOnlyBaProblem* imu = nullptr, ImuEstimate* state = nullptr) const;
  bool track(const std::vector<FeatureSet>& cameras, const SE3& predicted, const MotionOnlyBaProblem* imu,
             SE3* pose, std::vector<PointMatch>* matches, ImuEstimate* state) const;
  KeyFrameId best_reference(const std::vector<PointMatch>& matches) const;
  void accept(const MultiFrame& frame, const SE3& pose, KeyFrameId ref);
  LocalizedFrame process(const MultiFrame& frame, std::vector<FeatureSet> cameras, double extraction_ms);
};

bool Localizer::Impl::imu_problem(int64_t t_ns, MotionOnlyBaProblem* problem) const {
  if (!options.use_imu || !options.imu_factor || !inertial || imu.empty()) return false;
  ImuSamples samples;
  samples.reserve(imu.size() + 1);
  samples.push_back(imu.front());
  samples.front().t_ns = last_pose_t_ns;
  samples.insert(samples.end(), imu.begin(), imu.end());
  PreintegratedImu preintegration(bias, noise);
  try {
    preintegration.add_samples(samples, last_pose_t_ns, t_ns);
  } catch (const Error&) {
    return false;  // a gap in the IMU
  }
  BaKeyframe previous;
  previous.t_ns = last_pose_t_ns;
  previous.T_w_b = last_pose;
  previous.bias = bias;
  if (velocity && information) {
    previous.v_w = *velocity;
    problem->previous_prior_information = *information;
  } else {
    // Just relocalized: the pose is known well, the velocity hardly (finite differences when
    // there are two poses), the bias from the map's keyframe.
    if (before_last && before_last->first < last_pose_t_ns) {
      previous.v_w = (last_pose.translation() - before_last->second.translation()) /
                     (1e-9 * static_cast<double>(last_pose_t_ns - before_last->first));
    }
    Eigen::Matrix<double, 15, 1> sigma;
    sigma << Eigen::Vector3d::Constant(options.relocalized_position_sigma_m),
        Eigen::Vector3d::Constant(options.relocalized_rotation_sigma_rad),
        Eigen::Vector3d::Constant(options.relocalized_velocity_sigma_mps),
        Eigen::Vector3d::Constant(options.relocalized_gyro_bias_sigma),
        Eigen::Vector3d::Constant(options.relocalized_accel_bias_sigma);
    problem->previous_prior_information = Matrix15d(sigma.cwiseInverse().cwiseAbs2().asDiagonal());
  }
  problem->previous = previous;
  problem->imu = preintegration;
  problem->frame.t_ns = t_ns;
  problem->frame.v_w = previous.v_w;
  problem->frame.bias = bias;
  return true;
}

SE3 Localizer::Impl::predict(int64_t t_ns, bool* used_imu) const {
  *used_imu = false;
  const double dt = 1e-9 * static_cast<double>(t_ns - last_pose_t_ns);
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  SE3 delta;  // constant velocity: the last inter-frame motion, scaled to this interval
  if (before_last && before_last->first < last_pose_t_ns) {
    const double dt_last = 1e-9 * static_cast<double>(last_pose_t_ns - before_last->first);
    v_w = (last_pose.translation() - before_last->second.translation()) / dt_last;
    const Eigen::Matrix<double, 6, 1> xi = (before_last->second.inverse() * last_pose).log();
    delta = SE3::exp(xi * (dt / dt_last));
  }
  if (velocity) v_w = *velocity;
  if (options.use_imu && inertial && !imu.empty()) {
    try {
      ImuSamples samples;
      samples.reserve(imu.size() + 1);
      samples.push_back(imu.front());
      samples.front().t_ns = last_pose_t_ns;  // the first rate stands for the first interval
      samples.insert(samples.end(), imu.begin(), imu.end());
      NavState start;
      start.T_w_b = last_pose;
      start.v_w = v_w;
      const Eigen::Vector3d g_w(0.0, 0.0, -options.gravity_magnitude);
      const NavState s = propagate_imu(start, last_pose_t_ns, bias, samples, t_ns, g_w);
      *used_imu = true;
      return s.T_w_b;
    } catch (const Error&) {
      // a gap in the IMU: constant velocity
    }
  }
  return last_pose * delta;
}

void Localizer::Impl::search(const std::vector<FeatureSet>& cameras, const std::vector<MapPointId>& points,
                             const SE3& pose, double radius, std::vector<PointMatch>* matches) const {
  std::vector<const FeatureSet*> frames;
  for (const FeatureSet& f : cameras) frames.push_back(&f);
  ProjectionSearchOptions search;
  search.radius_px = radius;
  search.max_view_angle_rad = options.max_view_angle_rad;
  search.ratio = options.window_ratio;
  search.max_distance = frontend.distance_thresholds().loose;
  search_by_projection(map, rig, frontend, frames, points, pose, search, matches);
}

int Localizer::Impl::refine(const std::vector<FeatureSet>& cameras, SE3* pose, std::vector<PointMatch>* matches,
                            const MotionOnlyBaProblem* imu_part, ImuEstimate* state) const {
  if (matches->empty()) return 0;
  BaOptions ba = options.ba;
  for (const FeatureSet& f : cameras) {
    if (!f.empty()) {
      ba.scale_factor = f.scale_factor;
      break;
    }
  }
  MotionOnlyBaProblem problem;
  if (imu_part != nullptr) problem = *imu_part;
  problem.rig = &rig;
  problem.frame.T_w_b = *pose;
  for (const PointMatch& m : *matches) {
    const Keypoint& kp = cameras[static_cast<std::size_t>(m.camera)].keypoints[static_cast<std::size_t>(m.keypoint)];
    MotionOnlyObservation ob;
    ob.camera = m.camera;
    ob.P_w = map.point(m.point)->P_w;
    ob.uv = kp.uv.cast<double>();
    ob.octave = kp.octave;
    problem.observations.push_back(ob);
  }
  const MotionOnlyBaReport report = motion_only_bundle_adjustment(&problem, ba);
  *pose = problem.frame.T_w_b;
  if (imu_part != nullptr && state != nullptr) {
    state->v_w = problem.frame.v_w;
    state->bias = problem.frame.bias;
    state->information = report.information;
  }
  std::vector<PointMatch> kept;
  for (std::size_t i = 0; i < matches->size(); ++i) {
    if (!report.outlier[i]) kept.push_back((*matches)[i]);
  }
  *matches = std::move(kept);
  return static_cast<int>(matches->size());
}

bool Localizer::Impl::track(const std::vector<FeatureSet>& cameras, const SE3& predicted,
                            const MotionOnlyBaProblem* imu_part, SE3* pose, std::vector<PointMatch>* matches,
                            ImuEstimate* state) const {
  const std::vector<KeyFrameId> local = map.local_keyframes(reference, options.local_keyframes);
  const std::vector<MapPointId> points = map.points_seen_by(local);
  for (double radius : {options.search_radius_px, options.wide_search_radius_px}) {
    matches->clear();
    *pose = predicted;
    search(cameras, points, *pose, radius, matches);
    if (static_cast<int>(matches->size()) < options.min_tracked_inliers) continue;
    if (refine(cameras, pose, matches) < options.min_tracked_inliers) continue;
    // Again from the refined pose, closer: more matches, then the final pose.
    search(cameras, points, *pose, options.refine_search_radius_px, matches);
    if (refine(cameras, pose, matches, imu_part, state) >= options.min_tracked_inliers) return true;
  }
  return false;
}

KeyFrameId Localizer::Impl::best_reference(const std::vector<PointMatch>& matches) const {
  std::map<KeyFrameId, int> votes;
  for (const PointMatch& m : matches) {
    const MapPoint* mp = map.point(m.point);
    if (mp == nullptr) continue;
    std::set<KeyFrameId> seen;
    for (const PointObservation& o : mp->observations) {
      if (seen.insert(o.keyframe).second) ++votes[o.keyframe];
    }
  }
  KeyFrameId best = reference;
  int best_votes = 0;
  for (const auto& [id, n] : votes) {
    const KeyFrame* kf = map.keyframe(id);
    if (kf == nullptr || kf->bad) continue;
    if (n > best_votes) {
      best_votes = n;
      best = id;
    }
  }
  return best;
}

void Localizer::Impl::accept(const MultiFrame& frame, const SE3& pose, KeyFrameId ref) {
  if (localized) {
    before_last = std::make_pair(last_pose_t_ns, last_pose);
  } else {
    before_last.reset();
  }
  localized = true;
  last_pose = pose;
  last_pose_t_ns = frame.t_ns;
  reference = ref;
  imu.clear();
  if (information) {
    // the IMU BA's estimate, set by the caller
  } else if (const KeyFrame* kf = map.keyframe(ref)) {
    bias = kf->bias;  // the same IMU: its bias drifts slowly
  }
  trajectory.push_back({frame.t_ns, pose});
}

LocalizedFrame Localizer::Impl::process(const MultiFrame& frame, std::vector<FeatureSet> cameras,
                                        double extraction_ms) {
  Stopwatch frame_clock;
  if (cameras.size() != rig.size()) {
    throw Error("localizer: frame " + std::to_string(frame.index) + " has " + std::to_string(cameras.size()) +
                " cameras for a rig of " + std::to_string(rig.size()));
  }
  if (started && frame.t_ns <= last_t_ns) {
    throw Error("localizer: frame " + std::to_string(frame.index) + " is not later than the previous one");
  }
  if (!started) {
    started = true;
    first_t_ns = frame.t_ns;
    clock.restart();
  }
  last_t_ns = frame.t_ns;
  if (localized) {
    for (const ImuSample& s : frame.imu) {
      if (s.t_ns > last_pose_t_ns && (imu.empty() || s.t_ns > imu.back().t_ns)) imu.push_back(s);
    }
  }
  LocalizedFrame out;
  out.index = frame.index;
  out.t_ns = frame.t_ns;
  ++stats.frames;

  bool tracked = false;
  if (localized) {
    Stopwatch tracking_clock;
    const SE3 predicted = predict(frame.t_ns, &out.imu_prediction);
    SE3 pose;
    std::vector<PointMatch> matches;
    MotionOnlyBaProblem imu_part;
    out.imu_factor = imu_problem(frame.t_ns, &imu_part);
    ImuEstimate state;
    tracked = track(cameras, predicted, out.imu_factor ? &imu_part : nullptr, &pose, &matches, &state);
    if (tracked && out.imu_factor && state.information.rows() == 15) {
      velocity = state.v_w;
      information = Matrix15d(state.information);
      out.v_w = state.v_w;
    } else {
      velocity.reset();
      information.reset();
    }
    stats.tracking_ms.add(tracking_clock.elapsed_ms());
    if (tracked) {
      out.status = "tracking";
      out.inliers = static_cast<int>(matches.size());
      out.inliers_per_camera.assign(rig.size(), 0);
      for (const PointMatch& m : matches) ++out.inliers_per_camera[static_cast<std::size_t>(m.camera)];
      if (information) bias = state.bias;
      accept(frame, pose, best_reference(matches));
    } else {
      spdlog::debug("localizer: frame {}: tracking lost ({} matches after the last search{}, reference keyframe {}, "
                    "prediction {:.3f} m from the last pose)",
                    frame.index, matches.size(), out.imu_prediction ? ", IMU prediction" : "", reference,
                    (predicted.translation() - last_pose.translation()).norm());
      ++stats.tracking_losses;
      localized = false;
      frames_since_attempt = options.relocalize_every;  // try at once
    }
  }
  if (!tracked) {
    out.status = "relocalizing";
    ++frames_since_attempt;
    if (frames_since_attempt >= options.relocalize_every) {
      frames_since_attempt = 0;
      const RelocalizationAttempt attempt = relocalizer.relocalize(&cameras);
      out.relocalization_attempted = true;
      out.relocalization_ms = attempt.ms;
      ++stats.relocalization_attempts;
      stats.attempt_ms.add(attempt.ms);
      spdlog::debug("localizer: frame {}: relocalization {} in {:.1f} ms ({} candidates, {} verified, {} inliers{}{})",
                    frame.index, attempt.success ? "succeeded" : "failed", attempt.ms, attempt.num_candidates,
                    attempt.num_verified, attempt.num_inliers, attempt.success ? "" : ": ", attempt.reason);
      if (attempt.success) {
        ++stats.relocalization_successes;
        stats.successful_attempt_ms.add(attempt.ms);
        out.status = "relocalized";
        out.inliers = attempt.num_inliers;
        out.inliers_per_camera = attempt.inliers_per_camera;
        velocity.reset();
        information.reset();
        accept(frame, attempt.T_w_b, attempt.keyframe);
        if (!stats.relocalized) {
          stats.relocalized = true;
          stats.first_relocalization_frame = stats.frames - 1;
          stats.first_relocalization_sequence_s = 1e-9 * static_cast<double>(frame.t_ns - first_t_ns);
          stats.first_relocalization_wall_ms = clock.elapsed_ms();
        }
      }
    }
  }
  out.has_pose = out.status != "relocalizing";
  if (out.has_pose) {
    out.T_w_b = last_pose;
    out.reference = reference;
    ++stats.frames_localized;
    stats.inliers.add(out.inliers);
  }
  out.ms = frame_clock.elapsed_ms() + extraction_ms;
  stats.frame_ms.add(out.ms);
  stats.wall_s = clock.elapsed_ms() * 1e-3;
  return out;
}

Localizer::Localizer(const Map& map, const Rig& rig, const FeatureFrontend& frontend, const Vocabulary& vocabulary,
                     const LocalizerOptions& options, const ImuNoise& noise)
    : impl_(std::make_unique<Impl>(map, rig, frontend, vocabulary, options, noise)) {
  if (options.border_px < 0 || !(options.search_radius_px > 0.0) || !(options.wide_search_radius_px > 0.0) ||
      !(options.refine_search_radius_px > 0.0) || options.local_keyframes < 1 || options.min_tracked_inliers < 1 ||
      options.relocalize_every < 1) {
    throw Error(
        "localizer: border_px must be >= 0, search radii > 0, local_keyframes, min_tracked_inliers and "
        "relocalize_every >= 1");
  }
  Impl& s = *impl_;
  for (std::size_t k = 0; k < rig.size(); ++k) s.masks.push_back(make_valid_mask(rig.model(k), options.border_px));
  s.inertial = map.inertial();  // gravity-aligned with velocities: an IMU initialisation ran on it
  s.stats.map_keyframes = map.num_keyframes();
  s.stats.map_points = map.num_points();
  s.stats.retrieval = place_retrieval_name(options.relocalization.retrieval);
}

Localizer::~Localizer() = default;

LocalizedFrame Localizer::process(const MultiFrame& frame) {
  Impl& s = *impl_;
  if (frame.images.size() != s.rig.size()) {
    throw Error("localizer: frame " + std::to_string(frame.index) + " has " + std::to_string(frame.images.size()) +
                " images for a rig of " + std::to_string(s.rig.size()) + " cameras");
  }
  Stopwatch extraction;
  std::vector<FeatureSet> cameras(s.rig.size());
  for (std::size_t k = 0; k < s.rig.size(); ++k) {
    const cv::Mat& image = frame.images[k];
    cv::Mat gray = image;
    if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
    const CameraModel& model = s.rig.model(k);
    if (gray.cols != model.width() || gray.rows != model.height()) {
      throw Error("localizer: frame " + std::to_string(frame.index) + " camera " + std::to_string(k) + " is " +
                  std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + ", the calibration " +
                  std::to_string(model.width()) + "x" + std::to_string(model.height()));
    }
    s.frontend.extract(gray, s.masks[k], &cameras[k]);
  }
  return s.process(frame, std::move(cameras), extraction.elapsed_ms());
}

LocalizedFrame Localizer::process_features(const MultiFrame& frame, std::vector<FeatureSet> cameras) {
  return impl_->process(frame, std::move(cameras), 0.0);
}

const Trajectory& Localizer::trajectory() const { return impl_->trajectory; }
LocalizationStats Localizer::stats() const { return impl_->stats; }
bool Localizer::localized() const { return impl_->localized; }
bool Localizer::map_is_inertial() const { return impl_->inertial; }
const Relocalizer& Localizer::relocalizer() const { return impl_->relocalizer; }

}  // namespace geoflow
