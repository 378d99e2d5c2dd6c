// The map: keyframes and map points by id, their observation links, and the covisibility graph.
// Iteration is in id order everywhere, so deterministic runs stay bit-identical.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "map/keyframe.h"
#include "map/map_point.h"

namespace geoflow {

class Map {
 public:
  Map() = default;
  Map(const Map&) = delete;
  Map& operator=(const Map&) = delete;

  // Coarse lock for multi-step updates shared by tracking, local mapping and loop closing
  // (ORB-SLAM's map-update mutex). Single calls below do not lock by themselves.
  std::mutex& update_mutex() const { return update_mutex_; }

  // Takes ownership; assigns and returns a fresh id (the argument's id is ignored). Links the
  // keyframe after the newest keyframe in time (previous/next).
  KeyFrameId add_keyframe(std::unique_ptr<KeyFrame> keyframe);
  MapPointId add_point(std::unique_ptr<MapPoint> point);

  KeyFrame* keyframe(KeyFrameId id);              // nullptr when unknown
  const KeyFrame* keyframe(KeyFrameId id) const;
  MapPoint* point(MapPointId id);
  const MapPoint* point(MapPointId id) const;

  // Links keypoint (camera, keypoint) of keyframe kf with point pid in both directions and
  // updates the point's descriptor, normal and distance range. Replaces an older association of
  // that keypoint.
  void add_observation(MapPointId pid, KeyFrameId kf, int camera, int keypoint);
  void erase_observation(MapPointId pid, KeyFrameId kf, int camera, int keypoint);
  // Marks the point bad and removes all its observation links.
  void erase_point(MapPointId pid);
  // Marks the keyframe bad, removes its observations, relinks previous/next and merges its IMU
  // pre-integration into the next keyframe's. The first keyframe is never erased.
  void erase_keyframe(KeyFrameId kf);
  // Moves every observation of `from` to `into` (loop fusion), then erases `from`.
  void replace_point(MapPointId from, MapPointId into);
  // Recomputes a point's representative descriptor, normal and distance range.
  void update_point_statistics(MapPointId pid);

  // Covisibility: keyframes sharing at least min_shared points with kf, most shared first.
  std::vector<std::pair<KeyFrameId, int>> covisible_keyframes(KeyFrameId kf, int min_shared = 1) const;
  // kf and up to n - 1 of its best covisible keyframes (the local window of local BA).
  std::vector<KeyFrameId> local_keyframes(KeyFrameId kf, int n) const;
  // Good map points observed by any of the given keyframes, id order.
  std::vector<MapPointId> points_seen_by(const std::vector<KeyFrameId>& keyframes) const;

  std::vector<KeyFrameId> keyframe_ids() const;   // good keyframes, id (= time) order
  std::vector<MapPointId> point_ids() const;      // good points, id order
  std::size_t num_keyframes() const;              // good ones
  std::size_t num_points() const;
  KeyFrameId newest_keyframe() const;             // kNoKeyFrame when empty

  const std::map<KeyFrameId, std::unique_ptr<KeyFrame>>& all_keyframes() const { return keyframes_; }
  const std::map<MapPointId, std::unique_ptr<MapPoint>>& all_points() const { return points_; }

 private:
  std::map<KeyFrameId, std::unique_ptr<KeyFrame>> keyframes_;
  std::map<MapPointId, std::unique_ptr<MapPoint>> points_;
  KeyFrameId next_keyframe_id_ = 0;
  MapPointId next_point_id_ = 0;
  mutable std::mutex update_mutex_;
};

}  // namespace geoflow
