#include "loop/map_merge.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <mutex>

#include "common/error.h"

namespace geoflow {

bool merge_transform(const SE3& T_old_query, const SE3& T_new_query, const MapMergeOptions& options, SE3* T_old_new,
                     double* tilt_rad) {
  const SE3 T = T_old_query * T_new_query.inverse();
  Eigen::Matrix3d R = T.rotation();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d turned = R * z;
  *tilt_rad = std::acos(std::clamp(turned.dot(z), -1.0, 1.0));
  if (options.inertial) {
    if (*tilt_rad > options.max_tilt_rad) return false;
    // The smallest rotation taking R z back onto z, applied after R: what is left turns about z.
    R = Eigen::Quaterniond::FromTwoVectors(turned, z).toRotationMatrix() * R;
  }
  // The query keyframe lands exactly where it was verified.
  const Eigen::Vector3d t = T_old_query.translation() - R * T_new_query.translation();
  *T_old_new = SE3(Eigen::Quaterniond(R).normalized(), t);
  return true;
}

MapMergeReport merge_maps(Map* into, Map* from, KeyFrameId query, KeyFrameId candidate, const SE3& T_into_query,
                          const std::vector<PointMatch>& matches, const Rig& rig, const MapMergeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  MapMergeReport report;
  if (into == nullptr || from == nullptr || into == from) throw Error("merge_maps: two distinct maps needed");
  KeyFrameId merged_query = kNoKeyFrame;
  {
    std::scoped_lock lock(into->update_mutex(), from->update_mutex());
    const KeyFrame* q = from->keyframe(query);
    const KeyFrame* c = into->keyframe(candidate);
    if (q == nullptr || q->bad || c == nullptr || c->bad) {
      report.reason = "the query or the candidate keyframe is gone";
      return report;
    }
    if (!merge_transform(T_into_query, q->T_w_b, options, &report.T_into_from, &report.tilt_rad)) {
      report.reason = "the verified pose tilts the gravity-aligned map by " +
                      std::to_string(report.tilt_rad * 180.0 / 3.14159265358979323846) + " deg";
      return report;
    }
    from->apply_similarity(1.0, report.T_into_from.rotation(), report.T_into_from.translation());
    report.ids = move_map_contents(from, into);
    report.keyframes_moved = static_cast<int>(report.ids.keyframes.size());
    report.points_moved = static_cast<int>(report.ids.points.size());
    merged_query = report.ids.keyframe(query);
  }
  // The seam: the query's verified pose and its matches with the older map's points, as for a
  // loop (the correction left is the dropped tilt and the neighbourhood's misfit).
  LoopConstraint seam;
  seam.query = merged_query;
  seam.candidate = candidate;
  seam.T_w_query = T_into_query;
  seam.matches = matches;
  LoopCorrectionOptions correction = options.correction;
  correction.four_dof = options.inertial;
  report.seam = correct_loop(into, seam, correction);
  if (options.global_ba) report.global_ba = global_bundle_adjust_map(into, rig, options.inertial, options.global_ba_options);
  report.merged = true;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace geoflow
