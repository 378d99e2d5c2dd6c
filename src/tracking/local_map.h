// The tracker's copy of the local map: the good points seen by the reference keyframe and its
// best covisible keyframes, read once per frame under the map lock so the rest runs unlocked.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <unordered_map>
#include <vector>

#include "map/map.h"

namespace geoflow {

struct LocalMapPoint {
  MapPointId id = kNoMapPoint;
  Eigen::Vector3d P_w = Eigen::Vector3d::Zero();
  cv::Mat descriptor;  // shares the map point's data (descriptors are replaced, not edited)
  Eigen::Vector3d normal_w = Eigen::Vector3d::Zero();
  double min_distance = 0.0;
  double max_distance = 0.0;
};

class LocalMap {
 public:
  void add(const MapPoint& point);
  const LocalMapPoint* find(MapPointId id) const;
  const std::vector<LocalMapPoint>& points() const { return points_; }
  std::size_t size() const { return points_.size(); }

 private:
  std::vector<LocalMapPoint> points_;
  std::unordered_map<MapPointId, std::size_t> index_;
};

// Good points seen by `reference` and up to num_keyframes - 1 of its best covisible keyframes,
// in id order, then the good ones of `extra` (e.g. the points tracks are linked to) not yet in.
// The caller holds map.update_mutex().
LocalMap snapshot_local_map(const Map& map, KeyFrameId reference, int num_keyframes,
                            const std::vector<MapPointId>& extra);

}  // namespace geoflow
