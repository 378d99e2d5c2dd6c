// The map: keyframes and map points by id, their observation links, and the covisibility graph.
// Iteration is in id order everywhere, so deterministic runs stay bit-identical.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "camera/rig.h"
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

  // The rig whose cameras the keyframes hold: point normals and distance ranges are measured
  // from the camera centres. Without one the body origin stands in for every camera centre.
  void set_rig(std::shared_ptr<const Rig> rig) { rig_ = std::move(rig); }
  const Rig* rig() const { return rig_.get(); }

  // Takes ownership; assigns and returns a fresh id (the argument's id is ignored). Links the
  // keyframe after the newest keyframe in time (previous/next). The keyframe's point_ids that
  // name good points become observations (add_observation); those of bad points are cleared,
  // unknown ids throw Error. The point's observations given to add_point are linked likewise.
  KeyFrameId add_keyframe(std::unique_ptr<KeyFrame> keyframe);
  MapPointId add_point(std::unique_ptr<MapPoint> point);

  KeyFrame* keyframe(KeyFrameId id);              // nullptr when unknown
  const KeyFrame* keyframe(KeyFrameId id) const;
  MapPoint* point(MapPointId id);
  const MapPoint* point(MapPointId id) const;

  // Links keypoint (camera, keypoint) of keyframe kf with point pid in both directions and
  // updates the point's descriptor, normal and distance range. Replaces an older association of
  // that keypoint, and an older observation of pid by another keypoint of the same camera of kf
  // (a point is seen at most once per keyframe camera). Throws Error for unknown or bad ids
  // and indices out of range.
  void add_observation(MapPointId pid, KeyFrameId kf, int camera, int keypoint);
  // Removes that link (both directions) if it exists. A point left without observations is
  // marked bad.
  void erase_observation(MapPointId pid, KeyFrameId kf, int camera, int keypoint);
  // Marks the point bad and removes all its observation links.
  void erase_point(MapPointId pid);
  // Marks the keyframe bad, removes its observations, relinks previous/next and merges its IMU
  // pre-integration into the next keyframe's (next's then covers previous -> next; when only
  // next has one, it no longer spans an edge of the chain and is dropped). The first keyframe
  // (no previous), the newest one (no next: the tracker's pre-integration starts there) and
  // fixed keyframes are never erased: returns false for them and for unknown or bad ids.
  // The erased keyframe keeps its pose relative to its parent and one empty camera per rig
  // camera; its features, links, global vectors and pre-integration are released.
  bool erase_keyframe(KeyFrameId kf);
  // The pose keyframe kf has now: its own while good; a culled one follows the keyframe it was
  // culled beside (culled_parent * T_parent_b, recursively). False for unknown ids and chains
  // that end in an unknown keyframe.
  bool followed_pose(KeyFrameId kf, SE3* T_w_b) const;
  // Moves every observation of `from` to `into` (loop fusion), then erases `from`.
  void replace_point(MapPointId from, MapPointId into);
  // Recomputes a point's representative descriptor (the observation descriptor with the least
  // median distance to the others, ties to the earliest observation), normal and distance range.
  void update_point_statistics(MapPointId pid);
  // Only the normal and distance range: for callers that moved points or keyframes but left
  // every observation as it was (bundle adjustment, a similarity), whose descriptor therefore
  // stands. The descriptor's median is quadratic in the observations and cost 11 % of a
  // deterministic three-fisheye run when every BA recomputed it.
  void update_point_geometry(MapPointId pid);

  // Applies p -> s R p + t to every keyframe and point (good or bad): poses become
  // (R R_w_b, s R p_w_b + t), velocities s R v_w. Used to make the map metric and
  // gravity-aligned after IMU initialisation. Point statistics are recomputed.
  void apply_similarity(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

  // Centre of camera `camera` of keyframe kf in the world (the body origin without a rig).
  Eigen::Vector3d camera_center(const KeyFrame& kf, int camera) const;

  // Covisibility: keyframes sharing at least min_shared points with kf, most shared first.
  std::vector<std::pair<KeyFrameId, int>> covisible_keyframes(KeyFrameId kf, int min_shared = 1) const;
  // kf and up to n - 1 of its best covisible keyframes (the local window of local BA).
  std::vector<KeyFrameId> local_keyframes(KeyFrameId kf, int n) const;
  // Good map points observed by any of the given keyframes, id order.
  std::vector<MapPointId> points_seen_by(const std::vector<KeyFrameId>& keyframes) const;
  // The good keyframes outside `window` that observe `points`, those with the most such
  // observations first (ties: the newer), at most max: the fixed keyframes that hold a BA
  // window in place.
  std::vector<KeyFrameId> observers_outside(const std::vector<KeyFrameId>& window, const std::vector<MapPointId>& points,
                                            std::size_t max) const;

  std::vector<KeyFrameId> keyframe_ids() const;   // good keyframes, id (= time) order
  std::vector<MapPointId> point_ids() const;      // good points, id order
  std::size_t num_keyframes() const;              // good ones
  std::size_t num_points() const;
  KeyFrameId newest_keyframe() const;             // kNoKeyFrame when empty
  KeyFrameId oldest_keyframe() const;             // the first good one; kNoKeyFrame when empty

  // The ids the next add_keyframe / add_point will assign. Map persistence restores them so ids
  // made after a load never repeat a saved one; set_next_ids throws Error when an id would
  // not be above every id already in the map.
  KeyFrameId next_keyframe_id() const { return next_keyframe_id_; }
  MapPointId next_point_id() const { return next_point_id_; }
  void set_next_ids(KeyFrameId next_keyframe, MapPointId next_point);

  // Counts the corrections that moved the map's content in its world frame at once (a loop
  // correction): poses tracked before and after one are in different frames. Atomic, so a
  // record can read it without the update lock.
  uint64_t world_revision() const { return world_revision_.load(); }
  void note_world_correction() { ++world_revision_; }

  // Whether an IMU initialisation made the map gravity-aligned and metric with velocities and
  // biases estimated (saved with the map: keyframe velocities alone do not tell, the tracker
  // fills them before any initialisation). Atomic, like world_revision.
  bool inertial() const { return inertial_.load(); }
  void set_inertial(bool inertial) { inertial_ = inertial; }

  const std::map<KeyFrameId, std::unique_ptr<KeyFrame>>& all_keyframes() const { return keyframes_; }
  const std::map<MapPointId, std::unique_ptr<MapPoint>>& all_points() const { return points_; }

 private:
  // add_observation without the statistics update (the caller makes it); false when the
  // keypoint already observed the point.
  bool link_observation(MapPointId pid, KeyFrameId kf, int camera, int keypoint);
  void mark_bad(MapPoint* p);
  std::map<KeyFrameId, std::unique_ptr<KeyFrame>> keyframes_;
  std::map<MapPointId, std::unique_ptr<MapPoint>> points_;
  KeyFrameId next_keyframe_id_ = 0;
  MapPointId next_point_id_ = 0;
  std::shared_ptr<const Rig> rig_;
  mutable std::mutex update_mutex_;
  std::atomic<uint64_t> world_revision_{0};
  std::atomic<bool> inertial_{false};
};

}  // namespace geoflow
