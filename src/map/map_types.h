// Identifiers and small records shared by keyframes, map points and the map.
// Ids are never reused within a map, so they stay valid keys after culling.
#pragma once

#include <cstdint>

namespace geoflow {

using KeyFrameId = int64_t;
using MapPointId = int64_t;
constexpr KeyFrameId kNoKeyFrame = -1;
constexpr MapPointId kNoMapPoint = -1;

// Map point seen by keypoint `keypoint` of camera `camera` of keyframe `keyframe`.
struct PointObservation {
  KeyFrameId keyframe = kNoKeyFrame;
  int camera = 0;
  int keypoint = 0;
  bool operator==(const PointObservation& o) const {
    return keyframe == o.keyframe && camera == o.camera && keypoint == o.keypoint;
  }
};

}  // namespace geoflow
