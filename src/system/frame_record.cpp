#include "system/frame_record.h"

#include <map>
#include <mutex>

namespace geoflow {

Trajectory refine_frame_poses(const std::vector<FrameRecord>& records, const std::vector<MapFrameOfReference>& maps,
                              const SE3& T_b_c0) {
  std::vector<std::unique_lock<std::mutex>> locks;
  for (const MapFrameOfReference& m : maps) {
    if (m.map != nullptr) locks.emplace_back(m.map->update_mutex());
  }
  // Final poses in each record's map frame. A record whose keyframe is gone takes the correction
  // (refined pose * carried tracked pose^-1) of a neighbour (see the header); identity when none.
  std::vector<SE3> refined(records.size()), carried(records.size()), correction(records.size());
  std::vector<uint8_t> followed(records.size(), 0);  // refined from its reference keyframe
  for (std::size_t i = 0; i < records.size(); ++i) {
    const FrameRecord& r = records[i];
    if (!r.has_pose) continue;
    refined[i] = carried[i] = r.T_w_b;
    if (r.map_index >= maps.size()) continue;
    const MapFrameOfReference& m = maps[r.map_index];
    // The tracked pose carried into the map's current frame, and the scale since.
    double scale = 1.0;
    for (std::size_t g = r.imu_generation; g < m.imu_events.size(); ++g) {
      carried[i] = m.imu_events[g].transform_pose(carried[i]);
      scale *= m.imu_events[g].scale;
    }
    SE3 T_w_kf;
    if (m.map != nullptr && r.reference != kNoKeyFrame && m.map->followed_pose(r.reference, &T_w_kf)) {
      refined[i] = T_w_kf * scale_relative_body_pose(r.T_ref_b, scale, T_b_c0);
      correction[i] = refined[i] * carried[i].inverse();
      followed[i] = 1;
    }
  }
  // Nearest followed record before (then after) each record: of the same map and revision, and
  // of the same map in any revision (the former fallback).
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  auto same_world = [&](std::size_t a, std::size_t b) {
    return records[a].map_index == records[b].map_index && records[a].world_revision == records[b].world_revision;
  };
  std::vector<std::size_t> before_same(records.size(), kNone), before_map(records.size(), kNone);
  std::vector<std::size_t> after_same(records.size(), kNone);
  std::map<std::size_t, std::size_t> last_of_map;
  std::size_t last = kNone;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!records[i].has_pose) continue;
    if (last != kNone && same_world(last, i)) before_same[i] = followed[last] ? last : before_same[last];
    const auto it = last_of_map.find(records[i].map_index);
    if (it != last_of_map.end()) before_map[i] = it->second;
    if (followed[i]) last_of_map[records[i].map_index] = i;
    last = i;
  }
  last = kNone;
  for (std::size_t i = records.size(); i-- > 0;) {
    if (!records[i].has_pose) continue;
    if (last != kNone && same_world(last, i)) after_same[i] = followed[last] ? last : after_same[last];
    last = i;
  }
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!records[i].has_pose || followed[i] || records[i].map_index >= maps.size()) continue;
    const std::size_t from = before_same[i] != kNone ? before_same[i]
                             : after_same[i] != kNone ? after_same[i]
                                                      : before_map[i];
    refined[i] = (from != kNone ? correction[from] : SE3()) * carried[i];
  }
  std::vector<SE3> T_out_w(maps.size());
  for (std::size_t m = 0; m < maps.size(); ++m) {
    T_out_w[m] = maps[m].T_out_w;
    if (maps[m].tied && maps[m].tie_record < records.size() && records[maps[m].tie_record].has_pose) {
      T_out_w[m] = maps[m].tie_pose * refined[maps[m].tie_record].inverse();
    }
  }
  Trajectory out;
  out.reserve(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const FrameRecord& r = records[i];
    if (!r.has_pose) continue;
    if (!out.empty() && r.t_ns <= out.back().t_ns) continue;  // never a repeated time
    out.push_back({r.t_ns, r.map_index < maps.size() ? T_out_w[r.map_index] * refined[i] : refined[i], r.coasted});
  }
  return out;
}

}  // namespace geoflow
