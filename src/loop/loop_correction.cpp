#include "loop/loop_correction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>

#include "backend/sim3_algebra.h"
#include "common/error.h"
#include "loop/loop_fusion.h"

namespace geoflow {
namespace {

// The yaw-and-translation part of a world correction C that moves `from` to `to`: a
// visual-inertial map keeps gravity, so only the rotation about world z is applied, and the
// translation is chosen so that the query's position lands exactly where it was verified.
SE3 yaw_only_correction(const SE3& C, const SE3& from, const SE3& to) {
  const Eigen::Matrix3d R = C.rotation();
  const double yaw = std::atan2(R(1, 0) - R(0, 1), R(0, 0) + R(1, 1));
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return SE3(Rz, to.translation() - Rz * from.translation());
}

Sim3Transform sim3_of(const PoseGraphNode& n) { return sim3_from_se3(n.T_w_b, n.scale); }

// The edge i -> j that the nodes' current Sim(3) poses satisfy exactly (scale 1 for SE(3) nodes).
PoseGraphEdge edge_between(const std::vector<PoseGraphNode>& nodes, int i, int j, const Matrix6d& information) {
  const Sim3Transform S_i_j =
      compose(inverse(sim3_of(nodes[static_cast<std::size_t>(i)])), sim3_of(nodes[static_cast<std::size_t>(j)]));
  PoseGraphEdge e;
  e.i = i;
  e.j = j;
  e.T_i_j = S_i_j.T_target_source;
  e.scale_i_j = S_i_j.scale;
  e.information = information;
  return e;
}

}  // namespace

LoopCorrectionReport correct_loop(Map* map, const LoopConstraint& loop, const LoopCorrectionOptions& options) {
  if (map == nullptr) throw Error("correct_loop: null map");
  const auto start = std::chrono::steady_clock::now();
  LoopCorrectionReport report;

  std::vector<KeyFrameId> ids;
  std::map<KeyFrameId, int> index;
  std::vector<SE3> before;  // poses read for the graph
  std::vector<PoseGraphNode> nodes;
  std::vector<PoseGraphEdge> edges;
  {
    std::lock_guard<std::mutex> lock(map->update_mutex());
    const KeyFrame* query = map->keyframe(loop.query);
    const KeyFrame* candidate = map->keyframe(loop.candidate);
    if (query == nullptr || query->bad || candidate == nullptr || candidate->bad) return report;
    ids = map->keyframe_ids();
    for (std::size_t i = 0; i < ids.size(); ++i) index[ids[i]] = static_cast<int>(i);
    for (KeyFrameId id : ids) before.push_back(map->keyframe(id)->T_w_b);

    // The world correction of the query's neighbourhood.
    Sim3Transform C;
    if (options.seven_dof) {
      if (!(loop.scale > 0.0) || !std::isfinite(loop.scale)) {
        throw Error("correct_loop: loop scale " + std::to_string(loop.scale) + " is not finite and > 0");
      }
      C = compose(sim3_from_se3(loop.T_w_query, loop.scale), sim3_from_se3(query->T_w_b.inverse()));
    } else {
      SE3 C_rigid = loop.T_w_query * query->T_w_b.inverse();
      if (options.four_dof) C_rigid = yaw_only_correction(C_rigid, query->T_w_b, loop.T_w_query);
      C = sim3_from_se3(C_rigid);
    }
    report.query_correction_m = (C.apply(query->T_w_b.translation()) - query->T_w_b.translation()).norm();

    std::set<KeyFrameId> neighbourhood = {loop.query};
    for (const auto& [id, shared] : map->covisible_keyframes(loop.query, options.neighbourhood_min_shared)) {
      (void)shared;
      if (id != loop.candidate) neighbourhood.insert(id);
    }
    report.neighbourhood = static_cast<int>(neighbourhood.size());

    const KeyFrameId first = map->oldest_keyframe();
    nodes.resize(ids.size());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const KeyFrame& kf = *map->keyframe(ids[i]);
      if (neighbourhood.count(ids[i])) {
        const Sim3Transform corrected = compose(C, sim3_from_se3(kf.T_w_b));
        nodes[i].T_w_b = corrected.T_target_source;
        nodes[i].scale = corrected.scale;
        report.directly_corrected[ids[i]] = corrected.T_target_source;
      } else {
        nodes[i].T_w_b = kf.T_w_b;
      }
      nodes[i].fixed = kf.fixed || ids[i] == loop.candidate || ids[i] == first;
    }

    const Eigen::Matrix<double, 6, 6> odometry_information =
        options.odometry_weight * Eigen::Matrix<double, 6, 6>::Identity();
    std::set<std::pair<int, int>> linked;
    auto add_odometry = [&](int i, int j) {
      if (i == j || !linked.insert({std::min(i, j), std::max(i, j)}).second) return;
      // The relative pose as it was before the loop: what tracking and local BA measured.
      PoseGraphEdge e;
      e.i = i;
      e.j = j;
      e.T_i_j = before[static_cast<std::size_t>(i)].inverse() * before[static_cast<std::size_t>(j)];
      e.information = odometry_information;
      edges.push_back(e);
      ++report.odometry_edges;
    };
    for (std::size_t j = 0; j < ids.size(); ++j) {
      const KeyFrame& kf = *map->keyframe(ids[j]);
      auto prev = index.find(kf.previous);
      if (prev != index.end()) add_odometry(prev->second, static_cast<int>(j));
      for (const auto& [other, shared] : map->covisible_keyframes(ids[j], options.covisibility_edge_min_shared)) {
        (void)shared;
        auto it = index.find(other);
        if (it != index.end()) add_odometry(it->second, static_cast<int>(j));
      }
    }
    // Loop edges: the candidate to every directly corrected keyframe, as the verification put
    // them.
    const int c = index.at(loop.candidate);
    for (KeyFrameId id : neighbourhood) {
      PoseGraphEdge e = edge_between(nodes, c, index.at(id), options.loop_weight * Matrix6d::Identity());
      e.loop = true;
      edges.push_back(e);
      ++report.loop_edges;
    }
    report.keyframes = static_cast<int>(nodes.size());
  }

  report.pose_graph = options.seven_dof  ? optimize_pose_graph_7dof(&nodes, edges, options.pose_graph)
                       : options.four_dof ? optimize_pose_graph_4dof(&nodes, edges, options.pose_graph)
                                          : optimize_pose_graph_6dof(&nodes, edges, options.pose_graph);

  std::lock_guard<std::mutex> lock(map->update_mutex());
  map->note_world_correction();
  // Per keyframe, the world correction the graph found; applied to the current state so that a
  // refinement made meanwhile is kept.
  // A Sim(3) for seven_dof (the keyframe's points scale about it), else rigid.
  std::map<KeyFrameId, Sim3Transform> correction;
  report.min_scale = report.max_scale = 1.0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    KeyFrame* kf = map->keyframe(ids[i]);
    if (kf == nullptr || kf->bad) continue;
    const Sim3Transform C = compose(sim3_of(nodes[i]), inverse(sim3_from_se3(before[i])));
    correction[ids[i]] = C;
    kf->T_w_b = compose(C, sim3_from_se3(kf->T_w_b)).T_target_source;
    kf->v_w = C.scale * (C.T_target_source.quaternion() * kf->v_w);  // 4-DoF: the yaw change only
    report.min_scale = std::min(report.min_scale, C.scale);
    report.max_scale = std::max(report.max_scale, C.scale);
    report.max_keyframe_shift_m =
        std::max(report.max_keyframe_shift_m, (nodes[i].T_w_b.translation() - before[i].translation()).norm());
  }
  // Points follow the keyframe that made them (or their first observer when it is gone).
  for (MapPointId pid : map->point_ids()) {
    MapPoint* p = map->point(pid);
    auto it = correction.find(p->first_keyframe);
    if (it == correction.end()) {
      for (const PointObservation& o : p->observations) {
        it = correction.find(o.keyframe);
        if (it != correction.end()) break;
      }
    }
    if (it == correction.end()) continue;
    p->P_w = it->second.apply(p->P_w);
    ++report.points_moved;
  }
  // Fusion: the query's keypoints that the verifier matched with old points take the old point.
  KeyFrame* query = map->keyframe(loop.query);
  for (const PointMatch& m : loop.matches) {
    if (m.camera < 0 || static_cast<std::size_t>(m.camera) >= query->cameras.size() || m.keypoint < 0 ||
        static_cast<std::size_t>(m.keypoint) >= query->cameras[static_cast<std::size_t>(m.camera)].size()) {
      throw Error("correct_loop: match names keypoint " + std::to_string(m.keypoint) + " of camera " +
                  std::to_string(m.camera) + ", out of range of keyframe " + std::to_string(loop.query));
    }
    const PointFusion done = take_old_point(map, loop.query, m.camera, m.keypoint, m.point);
    if (done == PointFusion::kReplaced) ++report.points_fused;
    if (done == PointFusion::kObserved) ++report.observations_added;
  }
  report.applied = true;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace geoflow
