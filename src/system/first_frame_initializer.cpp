#include "system/first_frame_initializer.h"

#include <mutex>

#include "common/error.h"

namespace geoflow {

FirstFrameInitializer::FirstFrameInitializer(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                                             const FirstFrameInitializerOptions& options)
    : rig_(rig),
      frontend_(frontend),
      options_(options),
      builder_(rig, frontend, options.builder),
      triangulator_(rig, frontend, options.triangulation) {}

void FirstFrameInitializer::reset() {
  imu_.clear();
  first_t_ns_ = -1;
  keyframe_ = kNoKeyFrame;
  aligned_ = false;
}

int FirstFrameInitializer::build(const Frame& frame, Map* map, KeyFrameId* id) const {
  *id = builder_.insert(frame, map);
  int points = static_cast<int>(triangulator_.points_from_depth(map, *id).size());
  points += static_cast<int>(triangulator_.triangulate_across_cameras(map, *id).size());
  return points;
}

bool FirstFrameInitializer::initialize(const MultiFrame& input, Frame* frame, Map* map, bool* imu_initialized) {
  *imu_initialized = false;
  if (first_t_ns_ < 0) first_t_ns_ = input.t_ns;
  imu_.insert(imu_.end(), input.imu.begin(), input.imu.end());

  // Attitude and gyro bias from a rest at the start, when there is an IMU.
  Frame start = *frame;
  start.T_w_b = SE3();
  start.v_w.setZero();
  start.bias = ImuBias{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  start.imu_from_keyframe.reset();
  bool aligned = false;
  if (options_.use_imu && !imu_.empty()) {
    const StationaryEstimate rest = detect_stationary_start(imu_, options_.stationary);
    const double waited_s = 1e-9 * static_cast<double>(input.t_ns - first_t_ns_);
    if (rest.stationary && rest.t_end_ns >= input.t_ns - 50'000'000) {
      start.T_w_b = SE3(rest.R_w_b, Eigen::Vector3d::Zero());
      start.bias.b_g = rest.gyro_bias;
      aligned = true;
    } else if (waited_s < options_.max_wait_for_rest_s) {
      return false;  // wait for a rest period to measure gravity
    }
  }

  // Try on a scratch map first: a failed attempt must leave `map` empty.
  {
    Map scratch;
    scratch.set_rig(rig_);
    KeyFrameId id = kNoKeyFrame;
    if (build(start, &scratch, &id) < options_.min_points) return false;
  }
  KeyFrameId id = kNoKeyFrame;
  {
    std::lock_guard<std::mutex> lock(map->update_mutex());
    build(start, map, &id);
    KeyFrame* kf = map->keyframe(id);
    if (kf == nullptr) throw Error("first-frame initializer: the keyframe vanished");
    kf->fixed = true;  // the map origin
    for (std::size_t k = 0; k < frame->cameras.size() && k < kf->cameras.size(); ++k) {
      FrameCamera& c = frame->cameras[k];
      c.point_ids.assign(c.size(), kNoMapPoint);
      const KeyFrameCamera& kc = kf->cameras[k];
      for (std::size_t i = 0; i < c.size() && i < kc.point_ids.size(); ++i) {
        const MapPointId pid = kc.point_ids[i];
        const MapPoint* p = pid == kNoMapPoint ? nullptr : map->point(pid);
        if (p != nullptr && !p->bad) c.point_ids[i] = pid;
      }
    }
  }
  frame->T_w_b = start.T_w_b;
  frame->v_w = start.v_w;
  frame->bias = start.bias;
  frame->reference_keyframe = id;
  frame->imu_from_keyframe.reset();
  keyframe_ = id;
  aligned_ = aligned;
  *imu_initialized = aligned;
  return true;
}

}  // namespace geoflow
