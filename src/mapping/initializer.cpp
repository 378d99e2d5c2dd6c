#include "mapping/initializer.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "common/error.h"
#include "geometry/so3.h"
#include "geometry/triangulation.h"
#include "imu/stationary_detection.h"

namespace geoflow {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

bool frame_has_depth(const Frame& frame) {
  for (const FrameCamera& cam : frame.cameras) {
    for (float d : cam.depth) {
      if (d > 0.0f) return true;
    }
  }
  return false;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

std::vector<KeyFrameId> copy_map_into(const Map& source, Map* target) {
  std::map<KeyFrameId, KeyFrameId> new_id;
  std::vector<KeyFrameId> ids;
  for (KeyFrameId old : source.keyframe_ids()) {
    auto copy = std::make_unique<KeyFrame>(*source.keyframe(old));
    for (KeyFrameCamera& cam : copy->cameras) std::fill(cam.point_ids.begin(), cam.point_ids.end(), kNoMapPoint);
    const KeyFrameId id = target->add_keyframe(std::move(copy));
    new_id[old] = id;
    ids.push_back(id);
  }
  for (MapPointId old : source.point_ids()) {
    const MapPoint& p = *source.point(old);
    auto copy = std::make_unique<MapPoint>(p);
    copy->observations.clear();
    for (const PointObservation& o : p.observations) {
      auto it = new_id.find(o.keyframe);
      if (it != new_id.end()) copy->observations.push_back({it->second, o.camera, o.keypoint});
    }
    if (copy->observations.empty()) continue;
    auto first = new_id.find(p.first_keyframe);
    copy->first_keyframe = first != new_id.end() ? first->second : copy->observations.front().keyframe;
    target->add_point(std::move(copy));
  }
  return ids;
}

Initializer::Initializer(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                         const InitializerOptions& options)
    : rig_(rig),
      frontend_(frontend),
      options_(options),
      builder_(rig, frontend, options.builder),
      triangulator_(rig, frontend, options.triangulation) {}

void Initializer::reset() {
  reference_.reset();
  imu_.clear();
  stationary_checked_ = false;
}

std::optional<PreintegratedImu> Initializer::preintegrate(int64_t t0, int64_t t1) const {
  if (!options_.use_imu || imu_.size() < 2 || t1 <= t0) return std::nullopt;
  ImuBias bias;
  bias.b_g = gyro_bias_.b_g;
  PreintegratedImu pre(bias, options_.imu_noise);
  try {
    pre.add_samples(imu_, t0, t1);
  } catch (const Error&) {
    return std::nullopt;  // the samples do not cover the interval
  }
  return pre;
}

InitializationResult Initializer::add_frame(const Frame& frame, const ImuSamples& imu_since_previous,
                                            Map* map) {
  if (map == nullptr) throw Error("Initializer::add_frame: null map");
  if (frame.cameras.size() != rig_->size()) {
    throw Error("Initializer::add_frame: the frame has " + std::to_string(frame.cameras.size()) +
                " cameras but the rig " + std::to_string(rig_->size()));
  }
  for (const ImuSample& s : imu_since_previous) {
    if (imu_.empty() || s.t_ns > imu_.back().t_ns) imu_.push_back(s);
  }
  // A stationary start gives the gyro bias for the rotation prior (once, from the first second).
  if (options_.use_imu && !stationary_checked_ && imu_.size() >= 2 &&
      imu_.back().t_ns - imu_.front().t_ns >= 1'000'000'000) {
    stationary_checked_ = true;
    const StationaryEstimate rest = detect_stationary_start(imu_);
    if (rest.stationary) gyro_bias_.b_g = rest.gyro_bias;
  }

  InitializationResult result;
  if (options_.allow_metric && (metric_capable() || frame_has_depth(frame)) &&
      try_metric(frame, map, &result)) {
    reset();
    return result;
  }
  if (!reference_) {
    reference_ = frame;
    result.status = "reference frame set";
  } else if (try_motion(frame, map, &result)) {
    reset();
    return result;
  }
  // Keep the IMU samples from just before the reference on.
  if (reference_ && stationary_checked_) {
    const int64_t keep_from = reference_->t_ns - 100'000'000;
    auto it = std::find_if(imu_.begin(), imu_.end(), [&](const ImuSample& s) { return s.t_ns >= keep_from; });
    if (it != imu_.begin() && it != imu_.end()) imu_.erase(imu_.begin(), it - 1);
  }
  return result;
}

bool Initializer::try_metric(const Frame& frame, Map* map, InitializationResult* result) const {
  Map scratch;
  scratch.set_rig(rig_);
  std::unique_ptr<KeyFrame> kf = builder_.build(frame);
  kf->T_w_b = SE3();
  kf->v_w.setZero();
  kf->bias = gyro_bias_;
  kf->imu_from_previous.reset();
  const KeyFrameId id = scratch.add_keyframe(std::move(kf));
  // The frame's images let pairs far from parallel match on rotated views (every overlapping
  // pair counts, not only a parallel stereo pair).
  std::vector<cv::Mat> images;
  for (const FrameCamera& c : frame.cameras) images.push_back(c.image);
  TriangulationStats stats;
  triangulator_.triangulate_across_cameras(&scratch, id, &stats, &images);
  triangulator_.points_from_depth(&scratch, id);
  const int points = static_cast<int>(scratch.num_points());
  if (points < options_.min_metric_points) {
    result->status = "metric: " + std::to_string(points) + " points from overlap/depth (" +
                     std::to_string(stats.cross_camera_points) + " matched, " +
                     std::to_string(stats.cross_camera_searched_points) + " by epipolar search), need " +
                     std::to_string(options_.min_metric_points);
    return false;
  }
  result->keyframes = copy_map_into(scratch, map);
  result->initialized = true;
  result->metric = true;
  result->num_points = points;
  result->T_w_b = SE3();
  result->status = "metric initialisation from one frame";
  return true;
}

bool Initializer::try_motion(const Frame& frame, Map* map, InitializationResult* result) {
  const Frame& ref = *reference_;
  const double age_s = 1e-9 * static_cast<double>(frame.t_ns - ref.t_ns);
  auto replace_reference = [&](const std::string& why) {
    result->status = why + "; new reference frame";
    reference_ = frame;
    return false;
  };
  auto wait = [&](const std::string& why) {
    if (age_s > options_.max_reference_age_s) return replace_reference(why);
    result->status = why;
    return false;
  };

  // Correspondences by track id, per camera; the camera with the most does the two-view.
  std::size_t best_camera = 0;
  std::vector<Eigen::Vector3d> best_f1, best_f2;
  for (std::size_t c = 0; c < rig_->size(); ++c) {
    std::unordered_map<int64_t, std::size_t> in_ref;
    const FrameCamera& a = ref.cameras[c];
    for (std::size_t i = 0; i < a.track_ids.size(); ++i) {
      if (a.track_ids[i] >= 0) in_ref.emplace(a.track_ids[i], i);
    }
    std::vector<Eigen::Vector3d> f1, f2;
    const FrameCamera& b = frame.cameras[c];
    for (std::size_t i = 0; i < b.track_ids.size(); ++i) {
      auto it = in_ref.find(b.track_ids[i]);
      if (it == in_ref.end()) continue;
      Eigen::Vector3d x, y;
      if (!rig_->model(c).unproject(a.keypoints[it->second].uv.cast<double>(), &x) ||
          !rig_->model(c).unproject(b.keypoints[i].uv.cast<double>(), &y)) {
        continue;
      }
      f1.push_back(x);
      f2.push_back(y);
    }
    if (f1.size() > best_f1.size()) {
      best_camera = c;
      best_f1 = std::move(f1);
      best_f2 = std::move(f2);
    }
  }
  if (static_cast<int>(best_f1.size()) < options_.min_tracks) {
    return replace_reference("motion: " + std::to_string(best_f1.size()) + " tracks to the reference");
  }

  const SE3& T_b_c = rig_->T_b_c(best_camera);
  const std::optional<PreintegratedImu> pre = preintegrate(ref.t_ns, frame.t_ns);
  std::optional<Eigen::Matrix3d> R_prior;
  if (pre) R_prior = T_b_c.rotation().transpose() * pre->delta_R() * T_b_c.rotation();
  auto median_parallax_deg = [&](const Eigen::Matrix3d& R) {
    std::vector<double> angles;
    for (std::size_t i = 0; i < best_f1.size(); ++i) angles.push_back(angle_between(best_f1[i], R * best_f2[i]));
    return median(angles) * kRadToDeg;
  };
  if (R_prior && median_parallax_deg(*R_prior) < options_.min_median_parallax_deg) {
    return wait("motion: too little parallax");
  }

  RelativePoseOptions rpo = options_.relative_pose;
  rpo.seed = options_.relative_pose.seed + static_cast<uint64_t>(frame.index);
  const RelativePose rp = relative_pose_from_bearings(best_f1, best_f2, rpo, R_prior);
  if (!rp.success) return wait("motion: no relative pose");
  if (rp.num_inliers < options_.min_inlier_ratio * static_cast<double>(best_f1.size())) {
    return wait("motion: " + std::to_string(rp.num_inliers) + " of " + std::to_string(best_f1.size()) +
                " correspondences are inliers");
  }
  const Eigen::Matrix3d R = rp.T_c1_c2.rotation();
  if (median_parallax_deg(R) < options_.min_median_parallax_deg) return wait("motion: too little parallax");
  if (R_prior && so3_log(Eigen::Matrix3d(R_prior->transpose() * R)).norm() * kRadToDeg >
                     options_.max_rotation_disagreement_deg) {
    return wait("motion: vision and gyro rotations disagree");
  }

  // Scale: the inliers' median depth in the reference camera becomes initial_median_depth_m.
  std::vector<double> depths;
  for (std::size_t i = 0; i < best_f1.size(); ++i) {
    if (!rp.inliers[i]) continue;
    const std::optional<Eigen::Vector2d> d = two_view_depths(best_f1[i], best_f2[i], rp.T_c1_c2);
    if (d && (*d)(0) > 0.0 && (*d)(1) > 0.0) depths.push_back((*d)(0) * best_f1[i].norm());
  }
  const double m = median(depths);
  if (!(m > 0.0)) return wait("motion: no points in front");
  const SE3 T_c1_c2(rp.T_c1_c2.quaternion(), rp.T_c1_c2.translation() * (options_.initial_median_depth_m / m));
  const SE3 T_w_b2 = T_b_c * T_c1_c2 * T_b_c.inverse();

  Map scratch;
  scratch.set_rig(rig_);
  std::unique_ptr<KeyFrame> k1 = builder_.build(ref);
  k1->T_w_b = SE3();
  k1->v_w.setZero();
  k1->bias = gyro_bias_;
  k1->imu_from_previous.reset();
  std::unique_ptr<KeyFrame> k2 = builder_.build(frame);
  k2->T_w_b = T_w_b2;
  k2->v_w.setZero();
  k2->bias = gyro_bias_;
  k2->imu_from_previous = pre;
  const KeyFrameId id1 = scratch.add_keyframe(std::move(k1));
  const KeyFrameId id2 = scratch.add_keyframe(std::move(k2));
  triangulator_.triangulate_tracks(&scratch, id2, {id1});
  const int points = static_cast<int>(scratch.num_points());
  if (points < options_.min_points) {
    return wait("motion: " + std::to_string(points) + " points triangulated, need " +
                std::to_string(options_.min_points));
  }
  result->keyframes = copy_map_into(scratch, map);
  result->initialized = true;
  result->metric = false;
  result->num_points = points;
  result->T_w_b = T_w_b2;
  result->status = "two-view initialisation (camera " + std::to_string(best_camera) + ", " +
                   std::to_string(rp.num_inliers) + " inliers, " +
                   (R_prior ? "gyro rotation prior" : "8-point") + ")";
  return true;
}

}  // namespace geoflow
