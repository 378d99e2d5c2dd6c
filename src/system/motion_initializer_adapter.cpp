#include "system/motion_initializer_adapter.h"

#include <spdlog/spdlog.h>

#include <mutex>

#include "common/error.h"

namespace geoflow {

MotionInitializerAdapter::MotionInitializerAdapter(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                                                   const InitializerOptions& options)
    : initializer_(std::move(rig), frontend, options) {}

void MotionInitializerAdapter::reset() {
  initializer_.reset();
  keyframes_.clear();
  metric_ = false;
}

bool MotionInitializerAdapter::initialize(const MultiFrame& input, Frame* frame, Map* map, bool* imu_initialized) {
  *imu_initialized = false;  // the local mapper's visual-inertial initialisation follows
  if (held_) return false;
  InitializationResult result;
  {
    std::lock_guard<std::mutex> lock(map->update_mutex());
    result = initializer_.add_frame(*frame, input.imu, map);
  }
  if (result.status != last_status_) {
    spdlog::debug("initializer (frame {}): {}", frame->index, result.status);
    last_status_ = result.status;
  }
  if (!result.initialized) return false;
  if (result.keyframes.empty()) throw Error("initializer: success without keyframes");
  keyframes_ = result.keyframes;
  metric_ = result.metric;
  std::lock_guard<std::mutex> lock(map->update_mutex());
  const KeyFrame* kf = map->keyframe(result.keyframes.back());
  if (kf == nullptr) throw Error("initializer: its keyframe is not in the map");
  // The newest keyframe is this frame: its keypoints are the frame's, index for index.
  for (std::size_t k = 0; k < frame->cameras.size() && k < kf->cameras.size(); ++k) {
    FrameCamera& c = frame->cameras[k];
    c.point_ids.assign(c.size(), kNoMapPoint);
    const KeyFrameCamera& kc = kf->cameras[k];
    for (std::size_t i = 0; i < c.size() && i < kc.point_ids.size(); ++i) {
      const MapPoint* p = kc.point_ids[i] == kNoMapPoint ? nullptr : map->point(kc.point_ids[i]);
      if (p != nullptr && !p->bad) c.point_ids[i] = kc.point_ids[i];
    }
  }
  frame->T_w_b = kf->T_w_b;
  frame->v_w = kf->v_w;
  frame->bias = kf->bias;
  frame->reference_keyframe = kf->id;
  frame->imu_from_keyframe.reset();
  return true;
}

}  // namespace geoflow
