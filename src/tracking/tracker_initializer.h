// The hook through which the tracker hands frames to a map initializer (implemented by the
// mapping module) until the first keyframes and points exist.
#pragma once

#include "io/dataset_reader.h"
#include "map/frame.h"
#include "map/map.h"

namespace geoflow {

class TrackerInitializer {
 public:
  virtual ~TrackerInitializer() = default;

  // Called with every frame while the tracker is not initialised. `input` is the raw
  // multi-frame (images, depth, the IMU samples since the previous one); `frame` holds the
  // tracked features (track ids stable from frame to frame, Stage-2-checked, no map links)
  // and a pose guess (identity position; rotation integrated from the gyroscope when there is
  // an IMU). On success the initializer has added the first keyframes and points to `map`,
  // with the reference keyframe (normally the newest) made at or before this frame's time,
  // and has set frame->T_w_b, v_w, bias, reference_keyframe and cameras[k].point_ids (the map
  // point each of this frame's keypoints sees, kNoMapPoint when none); it returns true.
  // *imu_initialized says whether the state is metric and gravity-aligned with velocity and
  // bias estimates, so the tracker may use the IMU factor and IMU propagation.
  virtual bool initialize(const MultiFrame& input, Frame* frame, Map* map,
                          bool* imu_initialized) = 0;

  // The tracker dropped the current attempt (new map, reset): forget buffered frames.
  virtual void reset() {}
};

}  // namespace geoflow
