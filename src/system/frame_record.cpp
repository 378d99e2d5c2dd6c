#include "system/frame_record.h"

#include <mutex>

namespace geoflow {

Trajectory refine_frame_poses(const std::vector<FrameRecord>& records, const std::vector<MapFrameOfReference>& maps,
                              const SE3& T_b_c0) {
  Trajectory out;
  out.reserve(records.size());
  std::vector<std::unique_lock<std::mutex>> locks;
  for (const MapFrameOfReference& m : maps) {
    if (m.map != nullptr) locks.emplace_back(m.map->update_mutex());
  }
  const SE3 T_c0_b = T_b_c0.inverse();
  // Per map, the last correction (refined pose * carried tracked pose^-1); identity at first.
  std::vector<SE3> correction(maps.size());
  for (const FrameRecord& r : records) {
    if (!r.has_pose) continue;
    SE3 T_w_b = r.T_w_b;
    SE3 T_out_w;
    if (r.map_index < maps.size()) {
      const MapFrameOfReference& m = maps[r.map_index];
      T_out_w = m.T_out_w;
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
        T_w_b = kf->T_w_b * T_b_c0 * T_ckf_cb * T_c0_b;
        correction[r.map_index] = T_w_b * carried.inverse();
      } else {
        T_w_b = correction[r.map_index] * carried;
      }
    }
    if (!out.empty() && r.t_ns <= out.back().t_ns) continue;  // never a repeated time
    out.push_back({r.t_ns, T_out_w * T_w_b});
  }
  return out;
}

}  // namespace geoflow
