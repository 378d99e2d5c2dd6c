// The System's map merging: keyframes of the current map (started after a loss, or beside a
// loaded map) are queried against the map before it; once one is verified the current map is
// moved into that map's frame and merged (loop/map_merge), and tracking goes on there.
#include <spdlog/spdlog.h>

#include <map>
#include <mutex>

#include "common/error.h"
#include "loop/map_merge.h"
#include "system/system_impl.h"

namespace geoflow {
namespace {

MapMergeOptions merge_options(const SystemConfig& config, const SensorSetup& setup, const Rig& rig,
                              bool deterministic) {
  // The loop closer's correction and global BA settings (with their caps, lifted when
  // deterministic).
  const LoopCloserOptions loop = loop_closer_options(config, setup, rig, deterministic);
  MapMergeOptions o;
  o.inertial = setup.use_imu;
  o.correction = loop.correction;
  o.global_ba = loop.global_ba;
  o.global_ba_options = loop.global_ba_options;
  return o;
}

}  // namespace

void System::Impl::try_merge(const Frame& frame, KeyFrameId keyframe) {
  if (!merge_finder || maps.size() < 2) return;
  const std::size_t into_index = maps.size() - 2;
  // Only gravity-aligned maps merge by yaw and translation; without an IMU both must be metric.
  if (setup.use_imu && (!mapping->imu_initialized() || !map_inertial[into_index])) return;
  if (!setup.use_imu && rig->size() == 1 && !setup.use_depth) return;  // scales differ
  adopt_loop_vocabulary();
  std::vector<FeatureSet> cameras;
  SE3 T_new_query;
  {
    std::lock_guard<std::mutex> lock(map()->update_mutex());
    const KeyFrame* kf = map()->keyframe(keyframe);
    if (kf == nullptr || kf->bad) return;
    for (const KeyFrameCamera& c : kf->cameras) cameras.push_back(c.features);
    T_new_query = kf->T_w_b;
  }
  Stopwatch query_clock;
  RelocalizationAttempt attempt = merge_finder->relocalize(maps[into_index].get(), &cameras);
  attempt.ms = query_clock.elapsed_ms();
  ++stats.sessions.merge_attempts;
  stats.sessions.merge_query_ms.add(attempt.ms);
  if (!attempt.success) {
    spdlog::debug("system: keyframe {} not found in map {}: {}", keyframe, into_index, attempt.reason);
    return;
  }
  const MapMergeOptions options = merge_options(config, setup, *rig, deterministic);
  SE3 T_old_new;
  double tilt = 0.0;
  if (!merge_transform(attempt.T_w_b, T_new_query, options, &T_old_new, &tilt)) {
    spdlog::warn("system: keyframe {} verified in map {} ({} inliers) but its pose tilts gravity by {:.1f} deg: not merged",
                 keyframe, into_index, attempt.num_inliers, tilt * 180.0 / 3.14159265358979323846);
    return;
  }
  merge_into_previous(attempt, keyframe, frame);
}

void System::Impl::merge_into_previous(const RelocalizationAttempt& attempt, KeyFrameId query, const Frame& frame) {
  Stopwatch merge_clock;
  const std::size_t from_index = maps.size() - 1, into_index = from_index - 1;
  Map* from = map();
  Map* into = maps[into_index].get();
  if (loop) loop->wait_until_idle();
  const bool from_inertial = mapping->imu_initialized();
  mapping->stop();

  // The current map's records, baked into final poses in its own frame (its IMU initialisations
  // applied), each relative to its reference keyframe as that keyframe is now.
  std::vector<std::size_t> own;
  std::vector<FrameRecord> own_records;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (records[i].map_index != from_index) continue;
    own.push_back(i);
    own_records.push_back(records[i]);
    own_records.back().map_index = 0;
  }
  MapFrameOfReference reference;
  reference.map = from;
  reference.imu_events = mapping->imu_events_per_map()[from_index];
  const Trajectory baked = refine_frame_poses(own_records, {reference}, rig->T_b_c(0));
  std::map<int64_t, SE3> baked_at;
  for (const StampedPose& p : baked) baked_at[p.t_ns] = p.T_w_b;
  std::map<KeyFrameId, SE3> keyframe_poses;  // of the records' references, before the merge
  {
    std::lock_guard<std::mutex> lock(from->update_mutex());
    for (const FrameRecord& r : own_records) {
      const KeyFrame* kf = r.reference == kNoKeyFrame ? nullptr : from->keyframe(r.reference);
      if (kf != nullptr && !kf->bad) keyframe_poses[r.reference] = kf->T_w_b;
    }
  }

  const MapMergeOptions options = merge_options(config, setup, *rig, deterministic);
  const MapMergeReport report = merge_maps(into, from, query, attempt.keyframe, attempt.T_w_b, attempt.matches,
                                           *rig, options);
  if (!report.merged) {
    // Nothing was changed: mapping goes on in the current map.
    spdlog::warn("system: keyframe {} not merged into map {}: {}", query, into_index, report.reason);
    mapping->continue_in_map(from, from_index, true, from_inertial);
    return;
  }
  const SE3& T = report.T_into_from;

  // The records follow their keyframes into the merged map.
  const std::size_t generation = mapping->imu_events_per_map()[into_index].size();
  for (std::size_t i : own) {
    FrameRecord& r = records[i];
    r.map_index = into_index;
    r.imu_generation = generation;
    r.world_revision = into->world_revision();  // its pose is moved into `into`'s frame as it is now
    if (!r.has_pose) continue;
    const auto b = baked_at.find(r.t_ns);
    const SE3 pose = b != baked_at.end() ? b->second : r.T_w_b;
    r.T_w_b = T * pose;
    const auto kf = keyframe_poses.find(r.reference);
    const KeyFrameId moved = report.ids.keyframe(r.reference);
    if (kf != keyframe_poses.end() && moved != kNoKeyFrame) {
      r.T_ref_b = kf->second.inverse() * pose;
      r.reference = moved;
    } else {
      r.reference = kNoKeyFrame;
    }
  }
  maps.pop_back();
  maps_to_output.pop_back();
  ties.pop_back();
  map_inertial.pop_back();
  relocalizer->forget();
  merge_finder->forget();

  // Local mapping, loop closing and tracking go on in the merged map.
  const bool inertial = setup.use_imu && map_inertial[into_index];
  mapping->continue_in_map(into, into_index, true, inertial);
  if (loop) {
    loop->switch_map(into);
    for (KeyFrameId id : into->keyframe_ids()) loop->on_keyframe(id);
  }
  Frame f = frame;
  f.T_w_b = T * frame.T_w_b;
  f.v_w = T.rotation() * frame.v_w;
  f.reference_keyframe = report.ids.keyframe(frame.reference_keyframe);
  f.imu_from_keyframe.reset();
  {
    std::lock_guard<std::mutex> lock(into->update_mutex());
    for (FrameCamera& c : f.cameras) {
      for (MapPointId& pid : c.point_ids) {
        pid = report.ids.point(pid);
        // A point fused at the seam is bad now: the tracker finds its replacement again.
        const MapPoint* p = pid == kNoMapPoint ? nullptr : into->point(pid);
        if (p == nullptr || p->bad) pid = kNoMapPoint;
      }
    }
  }
  const bool tracker_imu = tracker->imu_initialized();
  tracker->start_new_map(into);
  tracker->initialize_from(f, tracker_imu && inertial);
  coast.valid = false;
  need_map_alignment = false;
  ++stats.sessions.merges;
  const double ms = merge_clock.elapsed_ms();
  stats.sessions.merge_ms.add(ms);
  spdlog::info("system: keyframe {} verified in map {} ({} inliers): merged {} keyframes and {} points into it "
               "(yaw {:.2f} deg, {:.3f} m, tilt dropped {:.2f} deg; {} points fused at the seam) in {:.0f} ms (seam "
               "correction {:.0f} ms, global BA {:.0f} ms)",
               query, into_index, attempt.num_inliers, report.keyframes_moved, report.points_moved,
               Eigen::AngleAxisd(T.rotation()).angle() * 180.0 / 3.14159265358979323846, T.translation().norm(),
               report.tilt_rad * 180.0 / 3.14159265358979323846, report.seam.points_fused, ms,
               1e3 * report.seam.seconds, 1e3 * report.global_ba.seconds);
}

}  // namespace geoflow
