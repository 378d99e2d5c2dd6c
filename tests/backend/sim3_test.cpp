// Sim(3) back-end pieces: group operations, the Sim3 manifold's invariants, the two-keyframe
// Sim(3) reprojection factor's and the 7-DoF pose-graph edge's Jacobians against central
// differences, and the 7-DoF pose graph removing scale drift from a loop (where 6-DoF cannot).
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "backend/jacobian_check.h"
#include "backend/pose_graph.h"
#include "backend/sim3_algebra.h"
#include "backend/sim3_manifold.h"
#include "backend/sim3_pose_graph_factor.h"
#include "backend/sim3_reprojection_factor.h"
#include "backend/test_rigs.h"
#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

Sim3Transform random_sim3(std::mt19937_64& rng, double t_scale, double phi_scale,
                          double log_s_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Vector6d xi = test::random_tangent(rng, t_scale, phi_scale);
  return {SE3::exp(xi), std::exp(log_s_scale * n(rng))};
}

Vector7d random_delta(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  Vector7d d;
  for (int i = 0; i < 7; ++i) d(i) = n(rng);
  return d;
}

std::vector<double> as_vector(const Sim3Params& p) { return {p.data(), p.data() + kSim3ParamSize}; }

TEST(Sim3Algebra, ComposeInverseAndRetractionAgree) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Sim3Transform a = random_sim3(rng, 2.0, 1.0, 0.5), b = random_sim3(rng, 2.0, 1.0, 0.5);
    const Eigen::Vector3d p(0.3 * trial, -1.0, 2.0);
    EXPECT_LT((compose(a, b).apply(p) - a.apply(b.apply(p))).norm(), 1e-12);
    EXPECT_LT((inverse(a).apply(a.apply(p)) - p).norm(), 1e-12);
    EXPECT_NEAR(compose(a, inverse(a)).scale, 1.0, 1e-12);
    const Vector7d d = random_delta(rng, 0.4);
    EXPECT_LT((sim3_boxminus(a, sim3_boxplus(a, d)) - d).norm(), 1e-12);
    // The retraction's scale part is exactly multiplicative.
    EXPECT_NEAR(sim3_boxplus(a, d).scale, a.scale * std::exp(d(6)), 1e-12);
  }
}

TEST(Sim3Manifold, InvariantsHold) {
  Sim3Manifold manifold;
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Sim3Transform x = random_sim3(rng, 2.0, 1.0, 0.5);
    const Vector7d delta = random_delta(rng, 0.3);
    const Sim3Transform y = sim3_boxplus(x, random_delta(rng, 0.3));
    const Eigen::VectorXd xv = sim3_to_params(x);
    Eigen::VectorXd yv = sim3_to_params(y);
    const Eigen::VectorXd dv = delta;
    using namespace ceres;  // the Ceres matchers are unqualified inside the macro
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, dv, yv, 1e-9);
  }
}

TEST(Sim3ReprojectionFactor, JacobiansMatchNumericInBothDirectionsAndEveryCamera) {
  const Rig rig = test::make_mixed_test_rig();
  Sim3Manifold sim3;
  std::mt19937_64 rng(5);
  for (std::size_t k = 0; k < rig.size(); ++k) {
    for (int trial = 0; trial < 5; ++trial) {
      const Sim3Transform S = random_sim3(rng, 0.3, 0.2, 0.3);
      // A point keyframe 2 sees in camera k, and the same point in keyframe 1's frame.
      const Eigen::Vector3d P_2 = test::random_visible_point(rig, k, SE3(), rng);
      const Eigen::Vector3d P_1 = inverse(S).apply(P_2);
      ReprojectionMeasurement m;
      m.camera = static_cast<int>(k);
      m.uv = Eigen::Vector2d(300.0, 200.0);
      m.sigma_px = 1.44;
      const std::vector<double> x = as_vector(sim3_to_params(S));

      const Sim3ReprojectionFactor forward(rig, m, P_1, Sim3Transfer::kForward);
      auto e = test::check_jacobians(forward, {x}, {&sim3});
      EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "forward, camera " << k;
      EXPECT_LT(e.ambient, 1e-5 * (1.0 + e.scale)) << "forward, camera " << k;

      // Keyframe 1 sees P_2 through S^-1: take keyframe 1 = identity-placed, point in its camera.
      const Eigen::Vector3d Q_1 = test::random_visible_point(rig, k, SE3(), rng);
      const Sim3ReprojectionFactor backward(rig, m, S.apply(Q_1), Sim3Transfer::kInverse);
      e = test::check_jacobians(backward, {x}, {&sim3});
      EXPECT_LT(e.tangent, 1e-5 * (1.0 + e.scale)) << "inverse, camera " << k;
      EXPECT_LT(e.ambient, 1e-5 * (1.0 + e.scale)) << "inverse, camera " << k;
    }
  }
}

TEST(Sim3ReprojectionFactor, ResidualIsTheWhitenedPixelErrorOfTheTransferredPoint) {
  const Rig rig = test::make_mixed_test_rig();
  std::mt19937_64 rng(6);
  const Sim3Transform S = random_sim3(rng, 0.3, 0.2, 0.3);
  const Eigen::Vector3d P_2 = test::random_visible_point(rig, 0, SE3(), rng);
  Eigen::Vector2d uv;
  ASSERT_TRUE(rig.project(0, SE3(), P_2, &uv));
  ReprojectionMeasurement m;
  m.uv = uv + Eigen::Vector2d(2.0, -1.0);
  m.sigma_px = 2.0;
  const Sim3ReprojectionFactor f(rig, m, inverse(S).apply(P_2), Sim3Transfer::kForward);
  const Sim3Params x = sim3_to_params(S);
  const double* params[] = {x.data()};
  double r[2];
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 1.0, 1e-9);
  EXPECT_NEAR(r[1], -0.5, 1e-9);
}

TEST(Sim3PoseGraphFactor, ZeroAtTheMeasurementAndJacobiansMatchNumeric) {
  Sim3Manifold sim3;
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    const Sim3Transform S_w_i = random_sim3(rng, 3.0, 1.0, 0.4),
                        S_w_j = random_sim3(rng, 3.0, 1.0, 0.4);
    const Sim3Transform S_i_j = compose(inverse(S_w_i), S_w_j);
    Matrix6d info = Matrix6d::Identity();
    info(0, 1) = info(1, 0) = 0.3;
    std::unique_ptr<ceres::CostFunction> f(make_sim3_pose_graph_factor(S_i_j, info, 4.0));
    const Sim3Params xi = sim3_to_params(S_w_i), xj = sim3_to_params(S_w_j);
    const double* params[] = {xi.data(), xj.data()};
    double r[7];
    ASSERT_TRUE(f->Evaluate(params, r, nullptr));
    EXPECT_LT(Eigen::Map<Vector7d>(r).norm(), 1e-9);

    // Off the measurement: a perturbed measurement, checked in tangent and ambient space.
    std::unique_ptr<ceres::CostFunction> g(
        make_sim3_pose_graph_factor(sim3_boxplus(S_i_j, random_delta(rng, 0.2)), info, 4.0));
    const auto e = test::check_jacobians(*g, {as_vector(xi), as_vector(xj)}, {&sim3, &sim3});
    EXPECT_LT(e.tangent, 1e-6 * (1.0 + e.scale));
    EXPECT_LT(e.ambient, 1e-6 * (1.0 + e.scale));
  }
  EXPECT_THROW(make_sim3_pose_graph_factor(Sim3Transform(), Matrix6d::Identity(), 0.0), Error);
  EXPECT_THROW(make_sim3_pose_graph_factor(Sim3Transform(), -Matrix6d::Identity(), 1.0), Error);
}

// A ring of keyframes whose odometry shrinks: step k's translation is scaled by s_k, falling
// linearly from 1 to 0.7, with a small rotation error (monocular scale drift). One loop edge,
// the last node seen from the first with the true relative pose and relative scale 1 / s_end
// (the last keyframe's map distances are s_end of the true ones: they must grow by 1 / s_end).
struct ScaleDriftLoop {
  static constexpr int kNodes = 40;
  std::vector<SE3> truth;
  std::vector<PoseGraphNode> nodes;
  std::vector<PoseGraphEdge> edges;
  double final_scale = 0.0;

  ScaleDriftLoop() {
    for (int k = 0; k < kNodes; ++k) {
      const double a = 2.0 * M_PI * k / kNodes;
      truth.push_back(
          SE3(so3_exp(Eigen::Vector3d(0.0, 0.0, a + M_PI / 2)),
              Eigen::Vector3d(5.0 * std::cos(a), 5.0 * std::sin(a), 0.2 * std::sin(2 * a))));
    }
    nodes.resize(kNodes);
    nodes[0].T_w_b = truth[0];
    nodes[0].fixed = true;
    for (int k = 0; k + 1 < kNodes; ++k) {
      const double s = 1.0 - 0.3 * (k + 1) / (kNodes - 1);
      SE3 step =
          truth[static_cast<std::size_t>(k)].inverse() * truth[static_cast<std::size_t>(k + 1)];
      step.translation() *= s;
      nodes[static_cast<std::size_t>(k + 1)].T_w_b =
          nodes[static_cast<std::size_t>(k)].T_w_b * step *
          SE3(so3_exp(Eigen::Vector3d(0.0, 0.0, 0.002)), Eigen::Vector3d::Zero());
      final_scale = s;
    }
    for (int k = 0; k + 1 < kNodes; ++k)
      edges.push_back(odometry_edge(nodes, k, k + 1, Matrix6d::Identity()));
    // The verified loop: the last keyframe's true pose seen from the first, and its scale.
    PoseGraphEdge loop;
    loop.i = 0;
    loop.j = kNodes - 1;
    loop.T_i_j = truth.front().inverse() * truth.back();
    loop.scale_i_j = 1.0 / final_scale;
    loop.loop = true;
    edges.push_back(loop);
  }

  double position_rmse() const {
    double sum = 0.0;
    for (int k = 0; k < kNodes; ++k) {
      sum += (nodes[static_cast<std::size_t>(k)].T_w_b.translation() -
              truth[static_cast<std::size_t>(k)].translation())
                 .squaredNorm();
    }
    return std::sqrt(sum / kNodes);
  }
};

TEST(PoseGraph, SevenDofRemovesScaleDriftThatSixDofCannot) {
  ScaleDriftLoop seven, six;
  const double before = seven.position_rmse();
  const PoseGraphReport r7 = optimize_pose_graph_7dof(&seven.nodes, seven.edges);
  // The same graph in SE(3): the loop edge without its scale.
  const PoseGraphReport r6 = optimize_pose_graph_6dof(&six.nodes, six.edges);
  std::printf(
      "scale-drift ring: position RMSE %.3f m; 7-DoF %.3f m (%d iterations), 6-DoF %.3f m\n",
      before, seven.position_rmse(), r7.iterations, six.position_rmse());
  EXPECT_GT(before, 1.0);
  EXPECT_LT(seven.position_rmse(), 0.15 * before);
  EXPECT_LT(seven.position_rmse(), 0.5 * six.position_rmse());
  // The fixed first node kept pose and scale; the last node took the loop's relative scale.
  EXPECT_EQ(seven.nodes[0].scale, 1.0);
  EXPECT_LT((seven.nodes[0].T_w_b.translation() - seven.truth[0].translation()).norm(), 1e-12);
  EXPECT_NEAR(seven.nodes.back().scale, 1.0 / seven.final_scale, 0.03);
  // Scales grow monotonically along the ring (the shrinking was monotonic).
  for (int k = 2; k < ScaleDriftLoop::kNodes; ++k) {
    EXPECT_GT(seven.nodes[static_cast<std::size_t>(k)].scale,
              seven.nodes[static_cast<std::size_t>(k - 1)].scale - 1e-3);
  }
  EXPECT_EQ(r7.gauge_node, -1);
}

TEST(PoseGraph, SevenDofRejectsBadScalesAndIndices) {
  std::vector<PoseGraphNode> nodes(3);
  std::vector<PoseGraphEdge> edges(1);
  edges[0].i = 0;
  edges[0].j = 5;
  EXPECT_THROW(optimize_pose_graph_7dof(&nodes, edges), Error);
  edges[0].j = 1;
  edges[0].scale_i_j = 0.0;
  EXPECT_THROW(optimize_pose_graph_7dof(&nodes, edges), Error);
  edges[0].scale_i_j = 1.0;
  nodes[2].scale = -1.0;
  EXPECT_THROW(optimize_pose_graph_7dof(&nodes, edges), Error);
}

}  // namespace
}  // namespace geoflow
