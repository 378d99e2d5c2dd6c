// Puts the mapping module's Initializer (metric from one frame, or two-view from motion) behind
// the tracker's TrackerInitializer hook and remembers the keyframes it made for local mapping.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mapping/initializer.h"
#include "tracking/tracker_initializer.h"

namespace geoflow {

class MotionInitializerAdapter : public TrackerInitializer {
 public:
  MotionInitializerAdapter(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                           const InitializerOptions& options);

  bool initialize(const MultiFrame& input, Frame* frame, Map* map, bool* imu_initialized) override;
  void reset() override;

  // The keyframes of the last successful initialisation (time order) and whether it was metric.
  const std::vector<KeyFrameId>& keyframes() const { return keyframes_; }
  bool metric() const { return metric_; }
  // While held, initialize() declines every frame (a loaded map is waiting for relocalization).
  void set_held(bool held) { held_ = held; }

 private:
  Initializer initializer_;
  std::vector<KeyFrameId> keyframes_;
  bool metric_ = false;
  bool held_ = false;
  std::string last_status_;  // logged when it changes
};

}  // namespace geoflow
