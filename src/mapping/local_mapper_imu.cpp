// LocalMapper's visual-inertial initialisation and refinements: the keyframe chain joined by
// pre-integrations goes to imu_initialization.h; on success the map is made gravity-aligned
// (and metric), states are set, and a full VI-BA follows.
#include <algorithm>
#include <map>

#include "mapping/local_mapper.h"

namespace geoflow {

SE3 ImuInitializationEvent::transform_pose(const SE3& T_w_b_old) const {
  const SE3 T_w_c = T_w_b_old * T_b_c0;
  const Eigen::Quaterniond q(R);
  const SE3 T_new_c(q * T_w_c.quaternion(), scale * (R * T_w_c.translation()));
  return T_new_c * T_b_c0.inverse();
}

SE3 scale_relative_body_pose(const SE3& T_a_b, double scale, const SE3& T_b_c0) {
  SE3 T_ca_cb = T_b_c0.inverse() * T_a_b * T_b_c0;
  T_ca_cb.translation() *= scale;
  return T_b_c0 * T_ca_cb * T_b_c0.inverse();
}

std::size_t LocalMapper::imu_refinements_planned() const {
  const bool monocular = rig_->size() == 1 && !options_.ba.use_depth;
  const std::size_t n = options_.imu_refine_at_s.size();
  return monocular ? n : std::min(n, options_.imu_refinements_for_rigs);
}

void LocalMapper::try_imu_initialization() {
  std::unique_lock<std::mutex> lock(map_->update_mutex());
  const KeyFrameId oldest = map_->oldest_keyframe();
  const KeyFrameId newest = map_->newest_keyframe();
  if (oldest == kNoKeyFrame) return;
  const double span_s = 1e-9 * static_cast<double>(map_->keyframe(newest)->t_ns - map_->keyframe(oldest)->t_ns);
  const bool initialized = imu_initialized();
  // Metric maps keep the first alignment: only the scale of a monocular map needs more data.
  if (initialized && (!scale_from_imu_ || imu_refinements_done_ >= imu_refinements_planned() ||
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
  // The newest ones only: an attempt per keyframe must not grow with the map.
  if (!initialized && static_cast<int>(chain.size()) > options_.imu_init_max_keyframes) {
    chain.resize(static_cast<std::size_t>(options_.imu_init_max_keyframes));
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
  // Refinements only run for maps the IMU gave the scale to, and refine it.
  opt.fix_scale = initialized ? false : metric_.load();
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
  // Culled keyframes keep their place beside their parent: the relative translation of the
  // camera-0 frames scales like the map.
  for (const auto& [id, kf] : map_->all_keyframes()) {
    if (kf->bad && kf->culled_parent != kNoKeyFrame)
      kf->T_parent_b = scale_relative_body_pose(kf->T_parent_b, event.scale, T_b_c0);
  }
  for (const auto& [pid, p] : map_->all_points()) p->P_w = event.scale * (event.R * p->P_w);
  for (MapPointId pid : map_->point_ids()) map_->update_point_geometry(pid);
  map_->set_inertial(true);
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    imu_initialized_ = true;
    if (!opt.fix_scale) scale_from_imu_ = true;
    metric_ = true;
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
