#include "system/frame_record.h"

#include <mutex>

namespace geoflow {

Trajectory refine_frame_poses(const std::vector<FrameRecord>& records, const std::vector<MapFrameOfReference>& maps,
                              const SE3& T_b_c0) {
  std::vector<std::unique_lock<std::mutex>> locks;
  for (const MapFrameOfReference& m : maps) {
    if (m.map != nullptr) locks.emplace_back(m.map->update_mutex());
  }
  const SE3 T_c0_b = T_b_c0.inverse();
  // Final poses in each record's map frame. Per map, the last correction (refined pose *
  // carried tracked pose^-1) stands in for frames whose keyframe is gone; identity at first.
  std::vector<SE3> refined(records.size());
  std::vector<SE3> correction(maps.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const FrameRecord& r = records[i];
    if (!r.has_pose) continue;
    refined[i] = r.T_w_b;
    if (r.map_index >= maps.size()) continue;
    const MapFrameOfReference& m = maps[r.map_index];
    // The tracked pose carried into the map's current frame, and the scale since.
    SE3 carried = r.T_w_b;
    double scale = 1.0;
    for (std::size_t g = r.imu_generation; g < m.imu_events.size(); ++g) {
      carried = m.imu_events[g].transform_pose(carried);
      scale *= m.imu_events[g].scale;
    }
    const KeyFrame* kf = (m.map == nullptr || r.reference == kNoKeyFrame) ? nullptr : m.map->keyframe(r.reference);
    if (kf != nullptr && !kf->bad) {
      // Relative pose of the camera-0 frames: rotation unchanged, translation scaled.
      SE3 T_ckf_cb = T_c0_b * r.T_ref_b * T_b_c0;
      T_ckf_cb.translation() *= scale;
      refined[i] = kf->T_w_b * T_b_c0 * T_ckf_cb * T_c0_b;
      correction[r.map_index] = refined[i] * carried.inverse();
    } else {
      refined[i] = correction[r.map_index] * carried;
    }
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
    out.push_back({r.t_ns, r.map_index < maps.size() ? T_out_w[r.map_index] * refined[i] : refined[i]});
  }
  return out;
}

}  // namespace geoflow
