#include "map/keyframe.h"

namespace geoflow {

void KeyFrameCamera::resize_associations() {
  const std::size_t n = features.keypoints.size();
  point_ids.resize(n, kNoMapPoint);
  depth.resize(n, 0.0f);
  track_ids.resize(n, -1);
}

int KeyFrame::num_associated() const {
  int count = 0;
  for (const KeyFrameCamera& camera : cameras) {
    for (MapPointId pid : camera.point_ids) {
      if (pid != kNoMapPoint) ++count;
    }
  }
  return count;
}

}  // namespace geoflow
