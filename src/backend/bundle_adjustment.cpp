#include "backend/bundle_adjustment.h"

#include <ceres/loss_function.h>
#include <ceres/ordered_groups.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "backend/imu_factor.h"
#include "backend/relative_pose_factor.h"
#include "backend/reprojection_factor.h"
#include "backend/se3_manifold.h"
#include "common/error.h"

namespace geoflow {
namespace {

enum class Role : unsigned char { kExcluded, kFixed, kFree };

void validate(const BaProblem& p, const BaOptions& o) {
  if (p.rig == nullptr || p.rig->size() == 0) throw Error("bundle adjustment: no camera rig");
  if (o.rounds < 1) throw Error("bundle adjustment: rounds must be >= 1");
  if (!(o.sigma0_px > 0.0) || !(o.scale_factor >= 1.0)) {
    throw Error("bundle adjustment: sigma0_px must be > 0 and scale_factor >= 1");
  }
  const int nk = static_cast<int>(p.keyframes.size());
  const int np = static_cast<int>(p.points.size());
  const int nc = static_cast<int>(p.rig->size());
  for (std::size_t i = 0; i < p.observations.size(); ++i) {
    const BaObservation& ob = p.observations[i];
    if (ob.keyframe < 0 || ob.keyframe >= nk || ob.point < 0 || ob.point >= np || ob.camera < 0 ||
        ob.camera >= nc || ob.octave < 0 || !ob.uv.allFinite()) {
      throw Error("bundle adjustment: observation " + std::to_string(i) +
                  " has an invalid keyframe, point, camera, octave or pixel");
    }
  }
  for (std::size_t i = 0; i < p.imu_edges.size(); ++i) {
    const BaImuEdge& e = p.imu_edges[i];
    if (e.from < 0 || e.from >= nk || e.to < 0 || e.to >= nk || e.from == e.to) {
      throw Error("bundle adjustment: IMU edge " + std::to_string(i) + " has invalid keyframes");
    }
  }
  for (std::size_t i = 0; i < p.relative_pose_edges.size(); ++i) {
    const BaRelativePoseEdge& e = p.relative_pose_edges[i];
    if (e.from < 0 || e.from >= nk || e.to < 0 || e.to >= nk || e.from == e.to) {
      throw Error("bundle adjustment: relative-pose edge " + std::to_string(i) +
                  " has invalid keyframes");
    }
  }
}

ReprojectionMeasurement make_measurement(const BaObservation& ob, const BaOptions& o,
                                         bool* with_depth) {
  ReprojectionMeasurement m;
  m.camera = ob.camera;
  m.uv = ob.uv;
  m.sigma_px = pixel_sigma(o.sigma0_px, o.scale_factor, ob.octave);
  *with_depth = o.use_depth && ob.depth >= o.min_depth && ob.depth <= o.max_depth;
  if (*with_depth) {
    m.depth = ob.depth;
    m.sigma_depth = o.depth_sigma_const + o.depth_sigma_quadratic * ob.depth * ob.depth;
  }
  return m;
}

// Parameter values Ceres optimises in place (allocated once, never reallocated).
// Every keyframe's blocks side by side in one vector: Ceres orders the blocks of an elimination
// group by address (std::set<double*>), so four separately allocated vectors would order the
// reduced camera system by wherever the allocator put them, and repeated runs in one process
// would differ in the last bits. One allocation keeps the order (keyframe by keyframe) fixed.
struct KeyframeParams {
  PoseParams pose;
  Eigen::Vector3d v, bg, ba;
};
struct States {
  std::vector<KeyframeParams> kf;
  std::vector<Eigen::Vector3d> P;
};

BaReport solve(BaProblem* p, std::vector<Role> kf, std::vector<Role> pt, const BaOptions& o) {
  const Rig& rig = *p->rig;
  const std::size_t nk = p->keyframes.size(), np = p->points.size(), no = p->observations.size();
  BaReport report;
  report.outlier.assign(no, false);
  report.used.assign(no, false);

  // Edges that touch at least one free keyframe pull their other end in as fixed.
  auto edge_used = [&](int a, int b) { return kf[a] == Role::kFree || kf[b] == Role::kFree; };
  for (const BaImuEdge& e : p->imu_edges) {
    if (!edge_used(e.from, e.to)) continue;
    if (kf[e.from] == Role::kExcluded) kf[e.from] = Role::kFixed;
    if (kf[e.to] == Role::kExcluded) kf[e.to] = Role::kFixed;
  }
  for (const BaRelativePoseEdge& e : p->relative_pose_edges) {
    if (!edge_used(e.from, e.to)) continue;
    if (kf[e.from] == Role::kExcluded) kf[e.from] = Role::kFixed;
    if (kf[e.to] == Role::kExcluded) kf[e.to] = Role::kFixed;
  }
  for (std::size_t k = 0; k < nk; ++k) {
    if (kf[k] == Role::kFree && p->keyframes[k].fixed) kf[k] = Role::kFixed;
  }
  for (std::size_t i = 0; i < np; ++i) {
    if (pt[i] == Role::kFree && p->points[i].fixed) pt[i] = Role::kFixed;
  }
  std::vector<int> imu_edges, rel_edges;
  for (std::size_t e = 0; e < p->imu_edges.size(); ++e) {
    if (edge_used(p->imu_edges[e].from, p->imu_edges[e].to)) imu_edges.push_back(int(e));
  }
  for (std::size_t e = 0; e < p->relative_pose_edges.size(); ++e) {
    const auto& r = p->relative_pose_edges[e];
    if (edge_used(r.from, r.to)) rel_edges.push_back(int(e));
  }

  // Observations between included keyframes and points; a point with no free keyframe and
  // itself fixed adds nothing but is harmless.
  std::vector<ReprojectionMeasurement> meas(no);
  std::vector<bool> with_depth(no, false);
  for (std::size_t i = 0; i < no; ++i) {
    const BaObservation& ob = p->observations[i];
    if (kf[ob.keyframe] == Role::kExcluded || pt[ob.point] == Role::kExcluded) continue;
    if (kf[ob.keyframe] != Role::kFree && pt[ob.point] != Role::kFree) continue;
    report.used[i] = true;
    bool d = false;
    meas[i] = make_measurement(ob, o, &d);
    with_depth[i] = d;
  }

  // Gauge: fix the first free keyframe's pose when nothing else anchors the problem.
  bool anchored = false;
  for (std::size_t k = 0; k < nk; ++k) anchored = anchored || kf[k] == Role::kFixed;
  for (std::size_t i = 0; i < np && !anchored; ++i) anchored = pt[i] == Role::kFixed;
  if (!anchored) {
    for (std::size_t k = 0; k < nk; ++k) {
      if (kf[k] == Role::kFree) {
        report.gauge_keyframe = static_cast<int>(k);
        break;
      }
    }
  }

  States s;
  s.kf.resize(nk);
  s.P.resize(np);
  for (std::size_t k = 0; k < nk; ++k) {
    const BaKeyframe& f = p->keyframes[k];
    s.kf[k].pose = pose_to_params(f.T_w_b);
    s.kf[k].v = f.v_w;
    s.kf[k].bg = f.bias.b_g;
    s.kf[k].ba = f.bias.b_a;
  }
  for (std::size_t i = 0; i < np; ++i) s.P[i] = p->points[i].P_w;

  // After each round: the chi-square test sets the outlier flags (a point the camera cannot
  // project fails it), and only observations that pass and lie inside the field of view with
  // a margin take part in the next round. A point right at a fisheye's rim would flip in and
  // out of the valid region between steps (each flip changes the cost by a constant).
  std::vector<bool> active(no, false);
  auto classify = [&]() {
    for (std::size_t i = 0; i < no; ++i) {
      if (!report.used[i]) continue;
      const BaObservation& ob = p->observations[i];
      const SE3 T_w_b = pose_from_params(s.kf[ob.keyframe].pose.data());
      double r[3];
      const bool ok = reprojection_residual(rig, meas[i], with_depth[i], T_w_b, s.P[ob.point], r,
                                            nullptr, nullptr);
      const double chi2 = r[0] * r[0] + r[1] * r[1] + (with_depth[i] ? r[2] * r[2] : 0.0);
      report.outlier[i] = !ok || chi2 > (with_depth[i] ? o.outlier_chi2_3dof : o.outlier_chi2_2dof);
      active[i] = !report.outlier[i] &&
                  inside_field_of_view(rig, ob.camera, T_w_b, s.P[ob.point], o.fov_margin_rad);
    }
  };
  // Before the first round every observation inside the field of view takes part.
  for (std::size_t i = 0; i < no; ++i) {
    if (!report.used[i]) continue;
    const BaObservation& ob = p->observations[i];
    active[i] = inside_field_of_view(rig, ob.camera, pose_from_params(s.kf[ob.keyframe].pose.data()),
                                     s.P[ob.point], o.fov_margin_rad);
    report.outlier[i] = !active[i];
  }

  SE3Manifold se3_manifold;
  ceres::HuberLoss huber2(std::sqrt(o.huber_chi2_2dof));
  ceres::HuberLoss huber3(std::sqrt(o.huber_chi2_3dof));
  ceres::CauchyLoss cauchy(o.relative_pose_cauchy_scale);

  int free_keyframes = 0;
  for (std::size_t k = 0; k < nk; ++k) free_keyframes += kf[k] == Role::kFree ? 1 : 0;

  for (int round = 0; round < o.rounds; ++round) {
    ceres::Problem::Options popt;
    popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    auto pose_block = [&](int k) {
      double* x = s.kf[k].pose.data();
      if (!problem.HasParameterBlock(x)) {
        problem.AddParameterBlock(x, kPoseParamSize, &se3_manifold);
        if (kf[k] != Role::kFree || k == report.gauge_keyframe)
          problem.SetParameterBlockConstant(x);
      }
      return x;
    };
    auto vector_block = [&](Eigen::Vector3d& v, bool fixed) {
      double* x = v.data();
      if (!problem.HasParameterBlock(x)) {
        problem.AddParameterBlock(x, 3);
        if (fixed) problem.SetParameterBlockConstant(x);
      }
      return x;
    };
    const bool robust = o.robust_last_round || round + 1 < o.rounds;
    for (std::size_t i = 0; i < no; ++i) {
      if (!active[i]) continue;
      const BaObservation& ob = p->observations[i];
      double* pose = pose_block(ob.keyframe);
      double* point = vector_block(s.P[ob.point], pt[ob.point] != Role::kFree);
      if (with_depth[i]) {
        problem.AddResidualBlock(new ReprojectionDepthFactor(rig, meas[i]),
                                 robust ? &huber3 : nullptr, pose, point);
      } else {
        problem.AddResidualBlock(new ReprojectionFactor(rig, meas[i]), robust ? &huber2 : nullptr,
                                 pose, point);
      }
    }
    for (int e : imu_edges) {
      BaImuEdge& edge = p->imu_edges[e];
      ImuBias b_i;
      b_i.b_g = s.kf[edge.from].bg;
      b_i.b_a = s.kf[edge.from].ba;
      if (edge.preintegration.needs_reintegration(b_i)) edge.preintegration.reintegrate(b_i);
      const int a = edge.from, b = edge.to;
      const bool fa = kf[a] != Role::kFree, fb = kf[b] != Role::kFree;
      problem.AddResidualBlock(new ImuFactor(edge.preintegration, o.gravity_w), nullptr,
                               pose_block(a), vector_block(s.kf[a].v, fa), vector_block(s.kf[a].bg, fa),
                               vector_block(s.kf[a].ba, fa), pose_block(b), vector_block(s.kf[b].v, fb),
                               vector_block(s.kf[b].bg, fb), vector_block(s.kf[b].ba, fb));
    }
    for (int e : rel_edges) {
      const BaRelativePoseEdge& edge = p->relative_pose_edges[e];
      problem.AddResidualBlock(new RelativePoseFactor(edge.T_from_to, edge.information), &cauchy,
                               pose_block(edge.from), pose_block(edge.to));
    }
    if (problem.NumResidualBlocks() == 0) {
      report.message = "nothing to optimise";
      break;
    }

    ceres::Solver::Options so;
    so.minimizer_type = ceres::TRUST_REGION;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.max_num_iterations = o.max_iterations;
    so.max_solver_time_in_seconds = o.max_solver_time_s;
    so.num_threads = o.num_threads;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    bool have_free_points = false;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (std::size_t i = 0; i < np; ++i) {
      double* x = s.P[i].data();
      if (problem.HasParameterBlock(x)) {
        ordering->AddElementToGroup(x, 0);
        have_free_points = have_free_points || !problem.IsParameterBlockConstant(x);
      }
    }
    if (have_free_points) {
      std::vector<double*> blocks;
      problem.GetParameterBlocks(&blocks);
      for (double* x : blocks) {
        if (!ordering->IsMember(x)) ordering->AddElementToGroup(x, 1);
      }
      so.linear_solver_ordering = ordering;
      const bool dense = o.linear_solver == BaLinearSolver::kDenseSchur ||
                         (o.linear_solver == BaLinearSolver::kAuto &&
                          free_keyframes <= o.dense_schur_max_keyframes);
      so.linear_solver_type = dense ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
    } else {
      so.linear_solver_type = free_keyframes <= o.dense_schur_max_keyframes
                                  ? ceres::DENSE_QR
                                  : ceres::SPARSE_NORMAL_CHOLESKY;
    }
    ceres::Solver::Summary summary;
    if (o.verbose) {
      so.minimizer_progress_to_stdout = true;
      so.logging_type = ceres::PER_MINIMIZER_ITERATION;
    }
    ceres::Solve(so, &problem, &summary);
    if (o.verbose) std::printf("%s\n", summary.FullReport().c_str());
    if (round == 0) report.initial_cost = summary.initial_cost;
    report.final_cost = summary.final_cost;
    report.iterations += static_cast<int>(summary.iterations.size());
    report.solve_time_s += summary.total_time_in_seconds;
    report.converged = summary.termination_type == ceres::CONVERGENCE;
    report.message = summary.BriefReport();
    report.rounds = round + 1;
    if (!summary.IsSolutionUsable()) throw Error("bundle adjustment failed: " + summary.message);
    classify();
  }

  for (std::size_t k = 0; k < nk; ++k) {
    if (kf[k] != Role::kFree) continue;
    BaKeyframe& f = p->keyframes[k];
    f.T_w_b = pose_from_params(s.kf[k].pose.data());
    f.v_w = s.kf[k].v;
    f.bias.b_g = s.kf[k].bg;
    f.bias.b_a = s.kf[k].ba;
  }
  for (std::size_t i = 0; i < np; ++i) {
    if (pt[i] == Role::kFree) p->points[i].P_w = s.P[i];
  }
  for (std::size_t i = 0; i < no; ++i) {
    if (!report.used[i]) continue;
    ++report.num_used;
    report.num_outliers += report.outlier[i] ? 1 : 0;
  }
  for (std::size_t k = 0; k < nk; ++k) {
    report.num_free_keyframes += kf[k] == Role::kFree ? 1 : 0;
    report.num_fixed_keyframes += kf[k] == Role::kFixed ? 1 : 0;
  }
  for (std::size_t i = 0; i < np; ++i) report.num_free_points += pt[i] == Role::kFree ? 1 : 0;
  return report;
}

}  // namespace

BaReport local_bundle_adjustment(BaProblem* problem, const std::vector<int>& window,
                                 const BaOptions& options) {
  if (problem == nullptr) throw Error("local bundle adjustment: null problem");
  validate(*problem, options);
  const std::size_t nk = problem->keyframes.size();
  std::vector<Role> kf(nk, Role::kExcluded), pt(problem->points.size(), Role::kExcluded);
  for (int k : window) {
    if (k < 0 || k >= static_cast<int>(nk)) {
      throw Error("local bundle adjustment: window keyframe " + std::to_string(k) +
                  " out of range");
    }
    kf[k] = Role::kFree;
  }
  for (const BaObservation& ob : problem->observations) {
    if (kf[ob.keyframe] == Role::kFree) pt[ob.point] = Role::kFree;
  }
  for (const BaObservation& ob : problem->observations) {
    if (pt[ob.point] != Role::kExcluded && kf[ob.keyframe] == Role::kExcluded) {
      kf[ob.keyframe] = Role::kFixed;
    }
  }
  return solve(problem, std::move(kf), std::move(pt), options);
}

BaReport local_bundle_adjustment(BaProblem* problem, int window_size, const BaOptions& options) {
  if (problem == nullptr) throw Error("local bundle adjustment: null problem");
  if (window_size < 1) throw Error("local bundle adjustment: window_size must be >= 1");
  const int nk = static_cast<int>(problem->keyframes.size());
  std::vector<int> window;
  for (int k = std::max(0, nk - window_size); k < nk; ++k) window.push_back(k);
  return local_bundle_adjustment(problem, window, options);
}

BaReport global_bundle_adjustment(BaProblem* problem, const BaOptions& options) {
  if (problem == nullptr) throw Error("global bundle adjustment: null problem");
  validate(*problem, options);
  std::vector<Role> kf(problem->keyframes.size(), Role::kFree);
  std::vector<Role> pt(problem->points.size(), Role::kFree);
  return solve(problem, std::move(kf), std::move(pt), options);
}

}  // namespace geoflow
