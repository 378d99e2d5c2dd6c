#include "map/map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>

#include "common/error.h"
#include "map/descriptor_medoid.h"

namespace geoflow {
namespace {

std::string kf_name(KeyFrameId id) { return "keyframe " + std::to_string(id); }
std::string point_name(MapPointId id) { return "map point " + std::to_string(id); }

}  // namespace

KeyFrameId Map::add_keyframe(std::unique_ptr<KeyFrame> keyframe) {
  if (!keyframe) throw Error("Map::add_keyframe: null keyframe");
  const KeyFrameId id = next_keyframe_id_++;
  keyframe->id = id;
  keyframe->bad = false;
  keyframe->next = kNoKeyFrame;
  keyframe->previous = newest_keyframe();
  // Links are made through add_observation only, so both directions always agree.
  std::vector<std::vector<MapPointId>> requested;
  for (KeyFrameCamera& camera : keyframe->cameras) {
    camera.resize_associations();
    requested.push_back(camera.point_ids);
    std::fill(camera.point_ids.begin(), camera.point_ids.end(), kNoMapPoint);
  }
  for (const std::vector<MapPointId>& ids : requested) {
    for (MapPointId pid : ids) {
      if (pid != kNoMapPoint && point(pid) == nullptr) {
        throw Error("Map::add_keyframe: the keyframe refers to unknown " + point_name(pid));
      }
    }
  }
  if (keyframe->previous != kNoKeyFrame) keyframes_.at(keyframe->previous)->next = id;
  keyframes_.emplace(id, std::move(keyframe));
  for (std::size_t c = 0; c < requested.size(); ++c) {
    for (std::size_t i = 0; i < requested[c].size(); ++i) {
      const MapPointId pid = requested[c][i];
      // A point culled since the tracker saw it is simply not linked.
      if (pid != kNoMapPoint && !point(pid)->bad) {
        add_observation(pid, id, static_cast<int>(c), static_cast<int>(i));
      }
    }
  }
  return id;
}

MapPointId Map::add_point(std::unique_ptr<MapPoint> point) {
  if (!point) throw Error("Map::add_point: null point");
  if (!point->P_w.allFinite()) throw Error("Map::add_point: the position is not finite");
  const MapPointId id = next_point_id_++;
  point->id = id;
  point->bad = false;
  const std::vector<PointObservation> requested = std::move(point->observations);
  point->observations.clear();
  if (point->first_keyframe == kNoKeyFrame && !requested.empty()) {
    point->first_keyframe = requested.front().keyframe;
  }
  points_.emplace(id, std::move(point));
  for (const PointObservation& o : requested) add_observation(id, o.keyframe, o.camera, o.keypoint);
  return id;
}

void Map::set_next_ids(KeyFrameId next_keyframe, MapPointId next_point) {
  const KeyFrameId min_keyframe = keyframes_.empty() ? 0 : keyframes_.rbegin()->first + 1;
  const MapPointId min_point = points_.empty() ? 0 : points_.rbegin()->first + 1;
  if (next_keyframe < min_keyframe || next_point < min_point) {
    throw Error("Map::set_next_ids: next ids (" + std::to_string(next_keyframe) + ", " +
                std::to_string(next_point) + ") must be at least (" +
                std::to_string(min_keyframe) + ", " + std::to_string(min_point) +
                "), above every id in the map");
  }
  next_keyframe_id_ = next_keyframe;
  next_point_id_ = next_point;
}

KeyFrame* Map::keyframe(KeyFrameId id) {
  auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second.get();
}
const KeyFrame* Map::keyframe(KeyFrameId id) const {
  auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second.get();
}
MapPoint* Map::point(MapPointId id) {
  auto it = points_.find(id);
  return it == points_.end() ? nullptr : it->second.get();
}
const MapPoint* Map::point(MapPointId id) const {
  auto it = points_.find(id);
  return it == points_.end() ? nullptr : it->second.get();
}

void Map::add_observation(MapPointId pid, KeyFrameId kf_id, int camera, int keypoint) {
  if (link_observation(pid, kf_id, camera, keypoint)) update_point_statistics(pid);
}

bool Map::link_observation(MapPointId pid, KeyFrameId kf_id, int camera, int keypoint) {
  MapPoint* p = point(pid);
  KeyFrame* kf = keyframe(kf_id);
  if (p == nullptr || p->bad) throw Error("Map::add_observation: unknown or bad " + point_name(pid));
  if (kf == nullptr || kf->bad) throw Error("Map::add_observation: unknown or bad " + kf_name(kf_id));
  if (camera < 0 || camera >= static_cast<int>(kf->cameras.size())) {
    throw Error("Map::add_observation: " + kf_name(kf_id) + " has no camera " +
                std::to_string(camera));
  }
  KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(camera)];
  cam.resize_associations();
  if (keypoint < 0 || keypoint >= static_cast<int>(cam.size())) {
    throw Error("Map::add_observation: camera " + std::to_string(camera) + " of " +
                kf_name(kf_id) + " has no keypoint " + std::to_string(keypoint));
  }
  const MapPointId old = cam.point_ids[static_cast<std::size_t>(keypoint)];
  if (old == pid) return false;
  if (old != kNoMapPoint) erase_observation(old, kf_id, camera, keypoint);
  // One observation per keyframe camera: an older keypoint of this camera lets go of the point.
  for (std::size_t i = 0; i < p->observations.size(); ++i) {
    const PointObservation o = p->observations[i];
    if (o.keyframe == kf_id && o.camera == camera) {
      cam.point_ids[static_cast<std::size_t>(o.keypoint)] = kNoMapPoint;
      p->observations.erase(p->observations.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
  }
  cam.point_ids[static_cast<std::size_t>(keypoint)] = pid;
  p->observations.push_back({kf_id, camera, keypoint});
  if (p->first_keyframe == kNoKeyFrame) p->first_keyframe = kf_id;
  return true;
}

void Map::erase_observation(MapPointId pid, KeyFrameId kf_id, int camera, int keypoint) {
  MapPoint* p = point(pid);
  if (p == nullptr) return;
  const PointObservation target{kf_id, camera, keypoint};
  auto it = std::find(p->observations.begin(), p->observations.end(), target);
  if (it == p->observations.end()) return;
  p->observations.erase(it);
  KeyFrame* kf = keyframe(kf_id);
  if (kf != nullptr && camera >= 0 && camera < static_cast<int>(kf->cameras.size())) {
    KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(camera)];
    if (keypoint >= 0 && keypoint < static_cast<int>(cam.point_ids.size()) &&
        cam.point_ids[static_cast<std::size_t>(keypoint)] == pid) {
      cam.point_ids[static_cast<std::size_t>(keypoint)] = kNoMapPoint;
    }
  }
  if (p->observations.empty()) {
    mark_bad(p);
  } else {
    update_point_statistics(pid);
  }
}

void Map::mark_bad(MapPoint* p) {
  // A culled point stays as a tombstone (ids held elsewhere still resolve) without its
  // descriptor and observation storage (a long run culls most of the points it makes).
  p->bad = true;
  std::vector<PointObservation>().swap(p->observations);
  p->descriptor.release();
}

void Map::erase_point(MapPointId pid) {
  MapPoint* p = point(pid);
  if (p == nullptr) return;
  for (const PointObservation& o : p->observations) {
    KeyFrame* kf = keyframe(o.keyframe);
    if (kf == nullptr || o.camera < 0 || o.camera >= static_cast<int>(kf->cameras.size())) continue;
    KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(o.camera)];
    if (o.keypoint >= 0 && o.keypoint < static_cast<int>(cam.point_ids.size()) &&
        cam.point_ids[static_cast<std::size_t>(o.keypoint)] == pid) {
      cam.point_ids[static_cast<std::size_t>(o.keypoint)] = kNoMapPoint;
    }
  }
  mark_bad(p);
}

bool Map::erase_keyframe(KeyFrameId kf_id) {
  KeyFrame* kf = keyframe(kf_id);
  if (kf == nullptr || kf->bad || kf->fixed) return false;
  if (kf->previous == kNoKeyFrame || kf->next == kNoKeyFrame) return false;
  KeyFrame* prev = keyframe(kf->previous);
  KeyFrame* next = keyframe(kf->next);
  if (prev == nullptr || next == nullptr) {
    throw Error("Map::erase_keyframe: broken previous/next chain at " + kf_name(kf_id));
  }

  // The IMU edge previous -> next is previous -> kf followed by kf -> next.
  if (next->imu_from_previous) {
    if (kf->imu_from_previous) {
      PreintegratedImu merged = *kf->imu_from_previous;
      merged.merge(*next->imu_from_previous);
      next->imu_from_previous = std::move(merged);
    } else {
      next->imu_from_previous.reset();
    }
  }
  prev->next = next->id;
  next->previous = prev->id;

  for (int c = 0; c < static_cast<int>(kf->cameras.size()); ++c) {
    KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(c)];
    for (int i = 0; i < static_cast<int>(cam.point_ids.size()); ++i) {
      const MapPointId pid = cam.point_ids[static_cast<std::size_t>(i)];
      if (pid != kNoMapPoint) erase_observation(pid, kf_id, c, i);
    }
  }
  kf->bad = true;
  kf->culled_parent = prev->id;
  kf->T_parent_b = prev->T_w_b.inverse() * kf->T_w_b;
  kf->previous = kNoKeyFrame;
  kf->next = kNoKeyFrame;
  // Only followed_pose still reads a culled keyframe: its features, links, bag-of-words
  // vectors and pre-integration go (on a 10-minute run two thirds of the keyframes made are
  // culled, and their features were most of the memory).
  for (KeyFrameCamera& cam : kf->cameras) cam = KeyFrameCamera();
  kf->unified_descriptor = GlobalDescriptor();
  kf->imu_from_previous.reset();
  return true;
}

bool Map::followed_pose(KeyFrameId kf_id, SE3* T_w_b) const {
  SE3 T_parent_kf;  // kf_id relative to the keyframe reached so far
  for (std::size_t hops = 0; hops <= keyframes_.size(); ++hops) {
    const KeyFrame* kf = keyframe(kf_id);
    if (kf == nullptr) return false;
    if (!kf->bad) {
      *T_w_b = kf->T_w_b * T_parent_kf;
      return true;
    }
    if (kf->culled_parent == kNoKeyFrame) return false;
    T_parent_kf = kf->T_parent_b * T_parent_kf;
    kf_id = kf->culled_parent;
  }
  return false;  // a cycle (never made by erase_keyframe)
}

void Map::replace_point(MapPointId from, MapPointId into) {
  if (from == into) return;
  MapPoint* src = point(from);
  MapPoint* dst = point(into);
  if (src == nullptr || dst == nullptr || dst->bad) {
    throw Error("Map::replace_point: unknown point, or " + point_name(into) + " is bad");
  }
  const std::vector<PointObservation> moved = src->observations;
  const int visible = src->visible, found = src->found;
  erase_point(from);
  for (const PointObservation& o : moved) {
    bool seen = false;
    for (const PointObservation& d : dst->observations) {
      if (d.keyframe == o.keyframe && d.camera == o.camera) seen = true;
    }
    // A keyframe camera that already sees `into` keeps that keypoint; the other one is freed.
    // One statistics update below for all of them.
    if (!seen) link_observation(into, o.keyframe, o.camera, o.keypoint);
  }
  dst->visible += visible;
  dst->found += found;
  update_point_statistics(into);
}

Eigen::Vector3d Map::camera_center(const KeyFrame& kf, int camera) const {
  if (rig_ && camera >= 0 && static_cast<std::size_t>(camera) < rig_->size()) {
    return kf.T_w_b * rig_->T_b_c(static_cast<std::size_t>(camera)).translation();
  }
  return kf.T_w_b.translation();
}

void Map::update_point_statistics(MapPointId pid) {
  MapPoint* p = point(pid);
  if (p == nullptr || p->bad || p->observations.empty()) return;

  // Representative descriptor: least median distance to the other observations' descriptors.
  std::vector<const uint8_t*> rows;
  DescriptorKind kind = DescriptorKind::kBinary256;
  int cols = 0, type = 0;  // of every row (checked)
  for (const PointObservation& o : p->observations) {
    const KeyFrame* kf = keyframe(o.keyframe);
    if (kf == nullptr || kf->bad) continue;
    const FeatureSet& fs = kf->cameras[static_cast<std::size_t>(o.camera)].features;
    if (o.keypoint < fs.descriptors.rows) {
      if (!rows.empty() && (fs.descriptors.cols != cols || fs.descriptors.type() != type)) {
        throw Error("Map: point " + std::to_string(pid) + " has descriptors of different shapes");
      }
      rows.push_back(fs.descriptors.ptr<uint8_t>(o.keypoint));
      cols = fs.descriptors.cols;
      type = fs.descriptors.type();
      kind = fs.kind;
    }
  }
  if (!rows.empty()) {
    p->descriptor = cv::Mat(1, cols, type);
    const std::size_t row_bytes = p->descriptor.elemSize() * static_cast<std::size_t>(cols);
    const std::size_t best = least_median_distance_index(kind, rows, static_cast<int>(row_bytes));
    std::memcpy(p->descriptor.data, rows[best], row_bytes);
  }
  update_point_geometry(pid);
}

void Map::update_point_geometry(MapPointId pid) {
  MapPoint* p = point(pid);
  if (p == nullptr || p->bad || p->observations.empty()) return;
  // Mean viewing direction and ORB-SLAM's scale-invariance distances from the reference view
  // (the creating keyframe when it still observes the point, else the first observation).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  const PointObservation* reference = nullptr;
  for (const PointObservation& o : p->observations) {
    const KeyFrame* kf = keyframe(o.keyframe);
    if (kf == nullptr || kf->bad) continue;
    const Eigen::Vector3d ray = p->P_w - camera_center(*kf, o.camera);
    if (ray.norm() > 0.0) normal += ray.normalized();
    if (reference == nullptr || (o.keyframe == p->first_keyframe &&
                                 reference->keyframe != p->first_keyframe)) {
      reference = &o;
    }
  }
  if (normal.norm() > 0.0) p->normal_w = normal.normalized();
  if (reference != nullptr) {
    const KeyFrame& kf = *keyframe(reference->keyframe);
    const FeatureSet& fs = kf.cameras[static_cast<std::size_t>(reference->camera)].features;
    const double distance = (p->P_w - camera_center(kf, reference->camera)).norm();
    const double level_scale =
        static_cast<double>(fs.keypoints[static_cast<std::size_t>(reference->keypoint)].scale);
    const double top = std::pow(static_cast<double>(std::max(1.0f, fs.scale_factor)),
                                std::max(0, fs.levels - 1));
    p->max_distance = distance * level_scale;
    p->min_distance = p->max_distance / top;
  }
}

void Map::apply_similarity(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  if (!(s > 0.0) || !std::isfinite(s) || !R.allFinite() || !t.allFinite()) {
    throw Error("Map::apply_similarity: scale must be positive and all values finite");
  }
  const Eigen::Quaterniond q(R);
  for (auto& [id, kf] : keyframes_) {
    kf->T_w_b = SE3(q * kf->T_w_b.quaternion(), s * (R * kf->T_w_b.translation()) + t);
    kf->v_w = s * (R * kf->v_w);
  }
  for (auto& [id, p] : points_) p->P_w = s * (R * p->P_w) + t;
  for (auto& [id, p] : points_) {
    if (!p->bad) update_point_geometry(id);
  }
}

std::vector<std::pair<KeyFrameId, int>> Map::covisible_keyframes(KeyFrameId kf_id,
                                                                 int min_shared) const {
  // Counted in a flat array over the span of observer ids rather than by sorting every
  // (point, observer) pair: the sort was three quarters of a loop correction's time (the
  // essential graph asks for every keyframe) and of neighbour fusion's. Same result: counts per
  // keyframe in id order, then most shared first (ties in id order).
  std::vector<std::pair<KeyFrameId, int>> result;
  const KeyFrame* kf = keyframe(kf_id);
  if (kf == nullptr || kf->bad) return result;
  std::vector<MapPointId> own;
  for (const KeyFrameCamera& cam : kf->cameras) {
    for (MapPointId pid : cam.point_ids) {
      if (pid != kNoMapPoint) own.push_back(pid);
    }
  }
  std::sort(own.begin(), own.end());
  own.erase(std::unique(own.begin(), own.end()), own.end());
  std::vector<const MapPoint*> points;
  KeyFrameId lo = std::numeric_limits<KeyFrameId>::max(), hi = std::numeric_limits<KeyFrameId>::min();
  for (MapPointId pid : own) {
    const MapPoint* p = point(pid);
    if (p == nullptr || p->bad) continue;
    points.push_back(p);
    for (const PointObservation& o : p->observations) {
      lo = std::min(lo, o.keyframe);
      hi = std::max(hi, o.keyframe);
    }
  }
  if (points.empty()) return result;
  const std::size_t span = static_cast<std::size_t>(hi - lo) + 1;
  std::vector<int> count(span, 0);
  std::vector<int> last_point(span, -1);  // a keyframe seeing a point in two cameras counts once
  for (std::size_t n = 0; n < points.size(); ++n) {
    for (const PointObservation& o : points[n]->observations) {
      if (o.keyframe == kf_id) continue;
      const std::size_t slot = static_cast<std::size_t>(o.keyframe - lo);
      if (last_point[slot] == static_cast<int>(n)) continue;
      last_point[slot] = static_cast<int>(n);
      ++count[slot];
    }
  }
  for (std::size_t slot = 0; slot < span; ++slot) {
    if (count[slot] < std::max(1, min_shared)) continue;
    const KeyFrameId id = lo + static_cast<KeyFrameId>(slot);
    const KeyFrame* k = keyframe(id);
    if (k != nullptr && !k->bad) result.emplace_back(id, count[slot]);
  }
  std::stable_sort(result.begin(), result.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  return result;
}

std::vector<KeyFrameId> Map::local_keyframes(KeyFrameId kf, int n) const {
  std::vector<KeyFrameId> result;
  const KeyFrame* k = keyframe(kf);
  if (k == nullptr || k->bad || n < 1) return result;
  result.push_back(kf);
  for (const auto& [id, shared] : covisible_keyframes(kf)) {
    if (static_cast<int>(result.size()) >= n) break;
    result.push_back(id);
  }
  return result;
}

std::vector<MapPointId> Map::points_seen_by(const std::vector<KeyFrameId>& ids) const {
  std::vector<MapPointId> seen;
  for (KeyFrameId id : ids) {
    const KeyFrame* kf = keyframe(id);
    if (kf == nullptr || kf->bad) continue;
    for (const KeyFrameCamera& cam : kf->cameras) {
      for (MapPointId pid : cam.point_ids) {
        if (pid != kNoMapPoint) seen.push_back(pid);
      }
    }
  }
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  // Good points only (looked up once each after the duplicates are gone).
  seen.erase(std::remove_if(seen.begin(), seen.end(),
                            [this](MapPointId pid) {
                              const MapPoint* p = point(pid);
                              return p == nullptr || p->bad;
                            }),
             seen.end());
  return seen;
}

std::vector<KeyFrameId> Map::observers_outside(const std::vector<KeyFrameId>& window,
                                               const std::vector<MapPointId>& points, std::size_t max) const {
  std::vector<KeyFrameId> inside = window;
  std::sort(inside.begin(), inside.end());
  std::map<KeyFrameId, int> outside;  // observations of the points by other keyframes
  for (MapPointId pid : points) {
    const MapPoint* p = point(pid);
    if (p == nullptr) continue;
    for (const PointObservation& o : p->observations) {
      if (!std::binary_search(inside.begin(), inside.end(), o.keyframe)) ++outside[o.keyframe];
    }
  }
  std::vector<std::pair<int, KeyFrameId>> ranked;
  for (const auto& [k, n] : outside) {
    const KeyFrame* kf = keyframe(k);
    if (kf != nullptr && !kf->bad) ranked.emplace_back(n, k);
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second > b.second;
  });
  std::vector<KeyFrameId> result;
  for (std::size_t i = 0; i < ranked.size() && i < max; ++i) result.push_back(ranked[i].second);
  return result;
}

std::vector<KeyFrameId> Map::keyframe_ids() const {
  std::vector<KeyFrameId> ids;
  for (const auto& [id, kf] : keyframes_) {
    if (!kf->bad) ids.push_back(id);
  }
  return ids;
}

std::vector<MapPointId> Map::point_ids() const {
  std::vector<MapPointId> ids;
  for (const auto& [id, p] : points_) {
    if (!p->bad) ids.push_back(id);
  }
  return ids;
}

std::size_t Map::num_keyframes() const {
  std::size_t n = 0;
  for (const auto& [id, kf] : keyframes_) n += kf->bad ? 0 : 1;
  return n;
}

std::size_t Map::num_points() const {
  std::size_t n = 0;
  for (const auto& [id, p] : points_) n += p->bad ? 0 : 1;
  return n;
}

KeyFrameId Map::newest_keyframe() const {
  for (auto it = keyframes_.rbegin(); it != keyframes_.rend(); ++it) {
    if (!it->second->bad) return it->first;
  }
  return kNoKeyFrame;
}

KeyFrameId Map::oldest_keyframe() const {
  for (const auto& [id, kf] : keyframes_) {
    if (!kf->bad) return id;
  }
  return kNoKeyFrame;
}

}  // namespace geoflow
