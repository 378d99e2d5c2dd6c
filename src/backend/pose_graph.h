// Pose-graph optimisation after a loop closure: 4-DoF (x, y, z, yaw) for visual-inertial maps,
// 6-DoF SE(3) for metric visual-only maps, 7-DoF Sim(3) for monocular visual-only maps.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "geometry/se3.h"

namespace geoflow {

struct PoseGraphNode {
  SE3 T_w_b;
  double scale = 1.0;  // 7-DoF only: p_w = scale R_w_b p_b + t_w_b (the keyframe's map scale)
  bool fixed = false;
};

// Relative pose T_i_j (p_i = T_i_j p_j) with information in the tangent order [rho; phi].
// Odometry edges normally come from the current estimates (so they are satisfied before the
// loop edges pull); loop edges from loop verification. Loop edges get a Cauchy kernel.
struct PoseGraphEdge {
  int i = 0;
  int j = 0;
  SE3 T_i_j;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
  bool loop = false;
  // 7-DoF only: the relative scale s_j / s_i and its information (log-scale units).
  double scale_i_j = 1.0;
  double scale_information = 1.0;
};

struct PoseGraphOptions {
  int max_iterations = 100;
  double max_solver_time_s = 2.0;
  // Cauchy kernel on loop edges, in whitened units; <= 0 (default) disables it. Loops arrive
  // verified (multi-camera PnP + RANSAC) and their residual before correction is the drift
  // itself (tens of sigmas), which a kernel would all but ignore.
  double loop_cauchy_scale = 0.0;
  int num_threads = 1;
};

struct PoseGraphReport {
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
  bool converged = false;
  double solve_time_s = 0.0;
  int gauge_node = -1;  // node fixed for the gauge when none was fixed
  std::string message;
};

// The edge T_i_j that the current estimates of nodes i and j satisfy exactly.
PoseGraphEdge odometry_edge(const std::vector<PoseGraphNode>& nodes, int i, int j,
                            const Eigen::Matrix<double, 6, 6>& information);

// SE(3) graph with RelativePoseFactor edges on the SE3 manifold. Writes the optimised poses
// into *nodes. If no node is fixed, node 0 is fixed for the gauge. Throws geoflow::Error for
// an edge whose indices are out of range.
PoseGraphReport optimize_pose_graph_6dof(std::vector<PoseGraphNode>* nodes,
                                         const std::vector<PoseGraphEdge>& edges,
                                         const PoseGraphOptions& options = PoseGraphOptions());

// 4-DoF graph: each node's position and yaw are optimised, its roll and pitch kept. Edge
// residuals follow PoseGraph4DofFactor, with the roll/pitch of node i taken from its current
// estimate; the 4x4 information is the 6x6 one restricted to [rho, yaw about world z].
PoseGraphReport optimize_pose_graph_4dof(std::vector<PoseGraphNode>* nodes,
                                         const std::vector<PoseGraphEdge>& edges,
                                         const PoseGraphOptions& options = PoseGraphOptions());

// 7-DoF graph: nodes are Sim(3) poses (T_w_b, scale), edges Sim(3) relative poses
// S_i_j = S_w_i^-1 S_w_j (T_i_j's translation in node i's scaled units, scale_i_j = s_j / s_i)
// (make_sim3_pose_graph_factor), so a loop can correct scale drift. Writes poses and scales into
// *nodes; gauge and errors as optimize_pose_graph_6dof (a fixed node keeps its scale too).
PoseGraphReport optimize_pose_graph_7dof(std::vector<PoseGraphNode>* nodes,
                                         const std::vector<PoseGraphEdge>& edges,
                                         const PoseGraphOptions& options = PoseGraphOptions());

}  // namespace geoflow
