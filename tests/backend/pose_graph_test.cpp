// Pose-graph optimisation: a loop with injected drift (yaw + translation for 4-DoF, full SE(3)
// for 6-DoF) is corrected by loop edges; 4-DoF keeps every node's roll and pitch.
#include "backend/pose_graph.h"

#include <gtest/gtest.h>

#include <cmath>

#include "backend/pose_graph_4dof_factor.h"
#include "common/error.h"
#include "geometry/so3.h"
#include "sim/trajectory.h"

namespace geoflow {
namespace {

constexpr int kNodes = 60;

std::vector<SE3> loop_ground_truth() {
  const auto traj = make_corridor_loop_trajectory(MotionStyle::kHandheld, 120.0, 3);
  std::vector<SE3> gt;
  for (int k = 0; k < kNodes; ++k) {
    // The whole loop except its very end, so the last node is near (but not at) the first.
    const double s = 0.97 * k / (kNodes - 1);
    gt.push_back(
        traj->at(traj->start_ns() + static_cast<int64_t>(s * (traj->end_ns() - traj->start_ns())))
            .T_w_b);
  }
  return gt;
}

double position_rmse(const std::vector<PoseGraphNode>& nodes, const std::vector<SE3>& gt) {
  double s = 0.0;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    s += (nodes[k].T_w_b.translation() - gt[k].translation()).squaredNorm();
  }
  return std::sqrt(s / gt.size());
}

double rotation_rmse_deg(const std::vector<PoseGraphNode>& nodes, const std::vector<SE3>& gt) {
  double s = 0.0;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    s += so3_log(Eigen::Matrix3d(gt[k].rotation().transpose() * nodes[k].T_w_b.rotation()))
             .squaredNorm();
  }
  return std::sqrt(s / gt.size()) * 180.0 / M_PI;
}

// Odometry edges from the drifted estimates, loop edges from ground truth.
std::vector<PoseGraphEdge> make_edges(const std::vector<PoseGraphNode>& nodes,
                                      const std::vector<SE3>& gt) {
  Matrix6d info = Matrix6d::Identity();
  info.topLeftCorner<3, 3>() *= 1.0 / (0.02 * 0.02);
  info.bottomRightCorner<3, 3>() *= 1.0 / (0.005 * 0.005);
  std::vector<PoseGraphEdge> edges;
  for (int k = 0; k + 1 < kNodes; ++k) edges.push_back(odometry_edge(nodes, k, k + 1, info));
  for (auto [i, j] : {std::pair{kNodes - 1, 0}, {kNodes - 2, 0}, {kNodes - 1, 1}}) {
    PoseGraphEdge e;
    e.i = i;
    e.j = j;
    e.T_i_j = gt[i].inverse() * gt[j];
    e.information = info;
    e.loop = true;
    edges.push_back(e);
  }
  return edges;
}

// Dead reckoning with a systematic error per step, as a drifting odometry produces: each
// increment of the ground truth is followed by a small yaw about world z and a world-frame
// offset (4-DoF, what visual-inertial odometry drifts in) or by a constant body-frame SE(3)
// error. (No scale error: a uniformly scaled loop still closes, so no pose graph without a
// scale per node can see it.)
std::vector<PoseGraphNode> dead_reckoning(const std::vector<SE3>& gt, bool four_dof) {
  std::vector<PoseGraphNode> nodes(gt.size());
  nodes[0].T_w_b = gt[0];
  Vector6d xi;
  xi << 0.004, -0.003, 0.002, 0.0008, -0.0006, 0.0025;
  for (std::size_t k = 0; k + 1 < gt.size(); ++k) {
    const SE3 step = gt[k].inverse() * gt[k + 1];
    const SE3 next = nodes[k].T_w_b * step;
    if (four_dof) {
      const Eigen::Matrix3d Rz = rotation_about_z(0.15 * M_PI / 180.0);
      const Eigen::Vector3d t0 = nodes[k].T_w_b.translation();
      nodes[k + 1].T_w_b = SE3(Eigen::Matrix3d(Rz * next.rotation()),
                               Eigen::Vector3d(t0 + Rz * (next.translation() - t0) +
                                               Eigen::Vector3d(0.01, -0.006, 0.004)));
    } else {
      nodes[k + 1].T_w_b = next * SE3::exp(xi);
    }
  }
  return nodes;
}

TEST(PoseGraph, FourDofCorrectsYawAndTranslationDrift) {
  const std::vector<SE3> gt = loop_ground_truth();
  std::vector<PoseGraphNode> nodes = dead_reckoning(gt, true);
  nodes[0].fixed = true;
  const std::vector<PoseGraphNode> before = nodes;
  const double rmse_before = position_rmse(nodes, gt);
  const PoseGraphReport r = optimize_pose_graph_4dof(&nodes, make_edges(nodes, gt));
  const double rmse_after = position_rmse(nodes, gt);
  std::printf("4-DoF: position RMSE %.3f -> %.4f m, rotation %.3f -> %.4f deg (%d iterations)\n",
              rmse_before, rmse_after, rotation_rmse_deg(before, gt), rotation_rmse_deg(nodes, gt),
              r.iterations);
  EXPECT_GT(rmse_before, 0.4);
  EXPECT_LT(rmse_after, 0.1 * rmse_before);
  EXPECT_LT(rotation_rmse_deg(nodes, gt), 0.2 * rotation_rmse_deg(before, gt));
  // Roll and pitch (the yaw-free part of the rotation) did not change.
  for (int k = 0; k < kNodes; ++k) {
    const Eigen::Matrix3d a =
        rotation_about_z(-yaw_of(before[k].T_w_b.rotation())) * before[k].T_w_b.rotation();
    const Eigen::Matrix3d b =
        rotation_about_z(-yaw_of(nodes[k].T_w_b.rotation())) * nodes[k].T_w_b.rotation();
    EXPECT_LT((a - b).norm(), 1e-9);
  }
  EXPECT_EQ(r.gauge_node, -1);
}

TEST(PoseGraph, SixDofCorrectsFullDrift) {
  const std::vector<SE3> gt = loop_ground_truth();
  std::vector<PoseGraphNode> nodes = dead_reckoning(gt, false);
  const std::vector<PoseGraphNode> before = nodes;
  const double rmse_before = position_rmse(nodes, gt);
  const PoseGraphReport r = optimize_pose_graph_6dof(&nodes, make_edges(nodes, gt));
  const double rmse_after = position_rmse(nodes, gt);
  std::printf("6-DoF: position RMSE %.3f -> %.4f m, rotation %.3f -> %.4f deg (%d iterations)\n",
              rmse_before, rmse_after, rotation_rmse_deg(before, gt), rotation_rmse_deg(nodes, gt),
              r.iterations);
  EXPECT_EQ(r.gauge_node, 0);  // nothing fixed: node 0 held for the gauge
  EXPECT_LT((nodes[0].T_w_b.translation() - gt[0].translation()).norm(), 1e-12);
  EXPECT_LT(rmse_after, 0.1 * rmse_before);
  // The least-squares optimum spreads the loop error over all edges, which is near but not at
  // the injected constant drift (rotation errors early in the loop move later positions).
  EXPECT_LT(rotation_rmse_deg(nodes, gt), 0.2 * rotation_rmse_deg(before, gt));
}

TEST(PoseGraph, RejectsBadEdgeIndices) {
  std::vector<PoseGraphNode> nodes(3);
  std::vector<PoseGraphEdge> edges(1);
  edges[0].i = 0;
  edges[0].j = 5;
  EXPECT_THROW(optimize_pose_graph_6dof(&nodes, edges), Error);
  EXPECT_THROW(optimize_pose_graph_4dof(&nodes, edges), Error);
  edges[0].j = 0;
  EXPECT_THROW(optimize_pose_graph_4dof(&nodes, edges), Error);
}

}  // namespace
}  // namespace geoflow
