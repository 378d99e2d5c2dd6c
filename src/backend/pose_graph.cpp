#include "backend/pose_graph.h"

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <cmath>
#include <memory>
#include <string>

#include "backend/pose_graph_4dof_factor.h"
#include "backend/relative_pose_factor.h"
#include "backend/se3_manifold.h"
#include "backend/sim3_manifold.h"
#include "backend/sim3_pose_graph_factor.h"
#include "common/error.h"

namespace geoflow {
namespace {

void validate(const std::vector<PoseGraphNode>* nodes, const std::vector<PoseGraphEdge>& edges) {
  if (nodes == nullptr) throw Error("pose graph: null nodes");
  const int n = static_cast<int>(nodes->size());
  for (std::size_t e = 0; e < edges.size(); ++e) {
    if (edges[e].i < 0 || edges[e].i >= n || edges[e].j < 0 || edges[e].j >= n ||
        edges[e].i == edges[e].j) {
      throw Error("pose graph: edge " + std::to_string(e) + " has invalid node indices");
    }
  }
}

int gauge_node(const std::vector<PoseGraphNode>& nodes) {
  for (const PoseGraphNode& n : nodes) {
    if (n.fixed) return -1;
  }
  return nodes.empty() ? -1 : 0;
}

ceres::Solver::Options solver_options(const PoseGraphOptions& o) {
  ceres::Solver::Options so;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  so.max_solver_time_in_seconds = o.max_solver_time_s;
  so.num_threads = o.num_threads;
  so.logging_type = ceres::SILENT;
  return so;
}

void fill_report(const ceres::Solver::Summary& s, PoseGraphReport* r) {
  r->initial_cost = s.initial_cost;
  r->final_cost = s.final_cost;
  r->iterations = static_cast<int>(s.iterations.size());
  r->converged = s.termination_type == ceres::CONVERGENCE;
  r->solve_time_s = s.total_time_in_seconds;
  r->message = s.BriefReport();
  if (!s.IsSolutionUsable()) throw Error("pose graph optimisation failed: " + s.message);
}

// Builds and solves a graph of one `Params` block per node on `manifold` (null: Euclidean;
// fixed nodes and the gauge node held), one cost function per edge from make_factor(edge
// index); loop edges get the Cauchy kernel when configured. Leaves *x untouched when there are
// no edges.
template <typename Params, typename MakeFactor>
void solve_on_manifold(const std::vector<PoseGraphNode>& nodes,
                       const std::vector<PoseGraphEdge>& edges, ceres::Manifold* manifold,
                       const MakeFactor& make_factor, const PoseGraphOptions& o,
                       std::vector<Params>* x, PoseGraphReport* report) {
  std::unique_ptr<ceres::LossFunction> cauchy;
  if (o.loop_cauchy_scale > 0.0) cauchy = std::make_unique<ceres::CauchyLoss>(o.loop_cauchy_scale);
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    problem.AddParameterBlock((*x)[k].data(), static_cast<int>(Params::RowsAtCompileTime),
                              manifold);
    if (nodes[k].fixed || static_cast<int>(k) == report->gauge_node)
      problem.SetParameterBlockConstant((*x)[k].data());
  }
  for (std::size_t e = 0; e < edges.size(); ++e) {
    problem.AddResidualBlock(make_factor(e), edges[e].loop ? cauchy.get() : nullptr,
                             (*x)[edges[e].i].data(), (*x)[edges[e].j].data());
  }
  if (edges.empty()) return;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(o), &problem, &summary);
  fill_report(summary, report);
}

}  // namespace

PoseGraphEdge odometry_edge(const std::vector<PoseGraphNode>& nodes, int i, int j,
                            const Eigen::Matrix<double, 6, 6>& information) {
  PoseGraphEdge e;
  e.i = i;
  e.j = j;
  e.T_i_j = nodes.at(i).T_w_b.inverse() * nodes.at(j).T_w_b;
  e.information = information;
  return e;
}

PoseGraphReport optimize_pose_graph_6dof(std::vector<PoseGraphNode>* nodes,
                                         const std::vector<PoseGraphEdge>& edges,
                                         const PoseGraphOptions& o) {
  validate(nodes, edges);
  PoseGraphReport report;
  report.gauge_node = gauge_node(*nodes);
  std::vector<PoseParams> x(nodes->size());
  for (std::size_t k = 0; k < nodes->size(); ++k) x[k] = pose_to_params((*nodes)[k].T_w_b);

  SE3Manifold manifold;
  solve_on_manifold(
      *nodes, edges, &manifold,
      [&](std::size_t e) { return new RelativePoseFactor(edges[e].T_i_j, edges[e].information); },
      o, &x, &report);
  if (edges.empty()) return report;
  for (std::size_t k = 0; k < nodes->size(); ++k) (*nodes)[k].T_w_b = pose_from_params(x[k].data());
  return report;
}

PoseGraphReport optimize_pose_graph_4dof(std::vector<PoseGraphNode>* nodes,
                                         const std::vector<PoseGraphEdge>& edges,
                                         const PoseGraphOptions& o) {
  validate(nodes, edges);
  PoseGraphReport report;
  report.gauge_node = gauge_node(*nodes);
  const std::size_t n = nodes->size();
  std::vector<Vector4d> x(n);
  std::vector<Eigen::Matrix3d> R0(n);
  for (std::size_t k = 0; k < n; ++k) {
    const SE3& T = (*nodes)[k].T_w_b;
    R0[k] = T.rotation();
    x[k] << T.translation(), yaw_of(R0[k]);
  }
  // Euclidean blocks (no manifold): x, y, z, yaw.
  solve_on_manifold(
      *nodes, edges, nullptr,
      [&](std::size_t k) {
        const PoseGraphEdge& e = edges[k];
        // A yaw change of node i is R_i exp(R_i^T e_z dyaw): restrict the 6x6 information to
        // [rho; that rotation direction].
        Eigen::Matrix<double, 6, 4> B = Eigen::Matrix<double, 6, 4>::Zero();
        B.topLeftCorner<3, 3>().setIdentity();
        B.block<3, 1>(3, 3) = R0[e.i].transpose() * Eigen::Vector3d::UnitZ();
        Matrix4d info = B.transpose() * e.information * B;
        info = 0.5 * (info + info.transpose()).eval();
        return PoseGraph4DofFactor::from_relative_pose(R0[e.i], e.T_i_j, info);
      },
      o, &x, &report);
  if (edges.empty()) return report;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Matrix3d R = rotation_about_z(x[k](3) - yaw_of(R0[k])) * R0[k];
    (*nodes)[k].T_w_b = SE3(R, Eigen::Vector3d(x[k].head<3>()));
  }
  return report;
}

PoseGraphReport optimize_pose_graph_7dof(std::vector<PoseGraphNode>* nodes,
                                         const std::vector<PoseGraphEdge>& edges,
                                         const PoseGraphOptions& o) {
  validate(nodes, edges);
  PoseGraphReport report;
  report.gauge_node = gauge_node(*nodes);
  std::vector<Sim3Params> x(nodes->size());
  for (std::size_t k = 0; k < nodes->size(); ++k) {
    const PoseGraphNode& n = (*nodes)[k];
    if (!(n.scale > 0.0) || !std::isfinite(n.scale)) {
      throw Error("pose graph: node " + std::to_string(k) +
                  " has a scale that is not finite and > 0");
    }
    x[k] = sim3_to_params(sim3_from_se3(n.T_w_b, n.scale));
  }
  for (std::size_t e = 0; e < edges.size(); ++e) {
    if (!(edges[e].scale_i_j > 0.0) || !std::isfinite(edges[e].scale_i_j)) {
      throw Error("pose graph: edge " + std::to_string(e) +
                  " has a scale that is not finite and > 0");
    }
  }
  Sim3Manifold manifold;
  solve_on_manifold(
      *nodes, edges, &manifold,
      [&](std::size_t e) {
        const PoseGraphEdge& edge = edges[e];
        return make_sim3_pose_graph_factor(sim3_from_se3(edge.T_i_j, edge.scale_i_j),
                                           edge.information, edge.scale_information);
      },
      o, &x, &report);
  if (edges.empty()) return report;
  for (std::size_t k = 0; k < nodes->size(); ++k) {
    const Sim3Transform S = sim3_from_params(x[k].data());
    (*nodes)[k].T_w_b = S.T_target_source;
    (*nodes)[k].scale = S.scale;
  }
  return report;
}

}  // namespace geoflow
