// Metric map initialisation from a single multi-frame, for rigs whose scale is observable at
// once (overlapping cameras, depth): cross-camera triangulation / depth points on the first
// keyframe, gravity and gyro bias from a stationary start when there is an IMU.
#pragma once

#include <memory>

#include "camera/rig.h"
#include "features/frontend.h"
#include "imu/imu_types.h"
#include "imu/stationary_detection.h"
#include "mapping/keyframe_builder.h"
#include "mapping/triangulator.h"
#include "tracking/tracker_initializer.h"

namespace geoflow {

struct FirstFrameInitializerOptions {
  int min_points = 60;                 // new map points the first keyframe needs
  bool use_imu = true;
  // With an IMU: wait up to this long for a rest period (gravity, gyro bias, zero velocity give
  // an IMU-initialised state at once); without one after that, the map starts unaligned and the
  // mapper's visual-inertial initialisation aligns it later.
  double max_wait_for_rest_s = 1.0;
  StationaryDetectionOptions stationary;
  KeyFrameBuilderOptions builder;
  TriangulatorOptions triangulation;
};

class FirstFrameInitializer : public TrackerInitializer {
 public:
  FirstFrameInitializer(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                        const FirstFrameInitializerOptions& options);

  bool initialize(const MultiFrame& input, Frame* frame, Map* map, bool* imu_initialized) override;
  void reset() override;

  // The keyframe of the last successful initialisation.
  KeyFrameId keyframe() const { return keyframe_; }
  // Whether that initialisation was gravity-aligned from a rest (IMU state known).
  bool imu_aligned() const { return aligned_; }

 private:
  // Builds the keyframe and its points into `map`; returns the new points.
  int build(const Frame& frame, Map* map, KeyFrameId* id) const;

  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend* frontend_;
  FirstFrameInitializerOptions options_;
  KeyFrameBuilder builder_;
  Triangulator triangulator_;
  ImuSamples imu_;
  int64_t first_t_ns_ = -1;
  KeyFrameId keyframe_ = kNoKeyFrame;
  bool aligned_ = false;
};

}  // namespace geoflow
