#include "backend/motion_only_ba.h"

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "backend/imu_factor.h"
#include "backend/prior_factors.h"
#include "backend/reprojection_factor.h"
#include "backend/se3_manifold.h"
#include "common/error.h"

namespace geoflow {
namespace {

struct StateBlocks {
  PoseParams pose;
  Eigen::Vector3d v, bg, ba;
  explicit StateBlocks(const BaKeyframe& f)
      : pose(pose_to_params(f.T_w_b)), v(f.v_w), bg(f.bias.b_g), ba(f.bias.b_a) {}
  void write(BaKeyframe* f) const {
    f->T_w_b = pose_from_params(pose.data());
    f->v_w = v;
    f->bias.b_g = bg;
    f->bias.b_a = ba;
  }
};

}  // namespace

MotionOnlyBaReport motion_only_bundle_adjustment(MotionOnlyBaProblem* p, const BaOptions& o) {
  if (p == nullptr) throw Error("motion-only BA: null problem");
  if (p->rig == nullptr || p->rig->size() == 0) throw Error("motion-only BA: no camera rig");
  if (o.rounds < 1) throw Error("motion-only BA: rounds must be >= 1");
  if (p->imu.has_value() != p->previous.has_value()) {
    throw Error("motion-only BA: the IMU part needs both `previous` and `imu`");
  }
  if (p->previous_prior_information && !p->imu) {
    throw Error("motion-only BA: a prior on the previous state needs the IMU part");
  }
  const Rig& rig = *p->rig;
  const std::size_t no = p->observations.size();
  for (std::size_t i = 0; i < no; ++i) {
    const MotionOnlyObservation& ob = p->observations[i];
    if (ob.camera < 0 || ob.camera >= static_cast<int>(rig.size()) || ob.octave < 0 ||
        !ob.uv.allFinite() || !ob.P_w.allFinite()) {
      throw Error("motion-only BA: observation " + std::to_string(i) +
                  " has an invalid camera, octave, pixel or point");
    }
  }
  const bool with_imu = p->imu.has_value();
  const bool previous_free = p->previous_prior_information.has_value();

  MotionOnlyBaReport report;
  report.outlier.assign(no, false);
  std::vector<ReprojectionMeasurement> meas(no);
  std::vector<bool> with_depth(no, false);
  for (std::size_t i = 0; i < no; ++i) {
    const MotionOnlyObservation& ob = p->observations[i];
    meas[i].camera = ob.camera;
    meas[i].uv = ob.uv;
    meas[i].sigma_px = pixel_sigma(o.sigma0_px, o.scale_factor, ob.octave);
    with_depth[i] = o.use_depth && ob.depth >= o.min_depth && ob.depth <= o.max_depth;
    if (with_depth[i]) {
      meas[i].depth = ob.depth;
      meas[i].sigma_depth = o.depth_sigma_const + o.depth_sigma_quadratic * ob.depth * ob.depth;
    }
  }

  StateBlocks cur(p->frame);
  StateBlocks prev(p->previous ? *p->previous : p->frame);
  // As in bundle_adjustment.cpp: the chi-square test sets the flags; observations that pass
  // and lie inside the field of view with a margin take part in the next round.
  std::vector<bool> active(no, false);
  auto classify = [&]() {
    const SE3 T = pose_from_params(cur.pose.data());
    for (std::size_t i = 0; i < no; ++i) {
      double r[3];
      const bool ok = reprojection_residual(rig, meas[i], with_depth[i], T, p->observations[i].P_w,
                                            r, nullptr, nullptr);
      const double chi2 = r[0] * r[0] + r[1] * r[1] + (with_depth[i] ? r[2] * r[2] : 0.0);
      report.outlier[i] = !ok || chi2 > (with_depth[i] ? o.outlier_chi2_3dof : o.outlier_chi2_2dof);
      active[i] =
          !report.outlier[i] &&
          inside_field_of_view(rig, meas[i].camera, T, p->observations[i].P_w, o.fov_margin_rad);
    }
  };
  {
    const SE3 T = pose_from_params(cur.pose.data());
    for (std::size_t i = 0; i < no; ++i) {
      active[i] =
          inside_field_of_view(rig, meas[i].camera, T, p->observations[i].P_w, o.fov_margin_rad);
      report.outlier[i] = !active[i];
    }
  }

  SE3Manifold se3_manifold;
  ceres::HuberLoss huber2(std::sqrt(o.huber_chi2_2dof));
  ceres::HuberLoss huber3(std::sqrt(o.huber_chi2_3dof));
  PreintegratedImu imu = with_imu ? *p->imu : PreintegratedImu();
  if (with_imu) {
    ImuBias b;
    b.b_g = prev.bg;
    b.b_a = prev.ba;
    if (imu.needs_reintegration(b)) imu.reintegrate(b);
  }

  for (int round = 0; round < o.rounds; ++round) {
    ceres::Problem::Options popt;
    popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    problem.AddParameterBlock(cur.pose.data(), kPoseParamSize, &se3_manifold);
    const bool robust = o.robust_last_round || round + 1 < o.rounds;
    int added = 0;
    for (std::size_t i = 0; i < no; ++i) {
      if (!active[i]) continue;
      const Eigen::Vector3d& P = p->observations[i].P_w;
      if (with_depth[i]) {
        problem.AddResidualBlock(new FixedPointReprojectionDepthFactor(rig, meas[i], P),
                                 robust ? &huber3 : nullptr, cur.pose.data());
      } else {
        problem.AddResidualBlock(new FixedPointReprojectionFactor(rig, meas[i], P),
                                 robust ? &huber2 : nullptr, cur.pose.data());
      }
      ++added;
    }
    if (with_imu) {
      problem.AddParameterBlock(prev.pose.data(), kPoseParamSize, &se3_manifold);
      problem.AddResidualBlock(new ImuFactor(imu, o.gravity_w), nullptr, prev.pose.data(),
                               prev.v.data(), prev.bg.data(), prev.ba.data(), cur.pose.data(),
                               cur.v.data(), cur.bg.data(), cur.ba.data());
      if (previous_free) {
        Vector9d vbb;
        const BaKeyframe& f = *p->previous;
        vbb << f.v_w, f.bias.b_g, f.bias.b_a;
        problem.AddResidualBlock(
            new InertialStatePriorFactor(f.T_w_b, vbb, *p->previous_prior_information), nullptr,
            prev.pose.data(), prev.v.data(), prev.bg.data(), prev.ba.data());
      } else {
        for (double* x : {prev.pose.data(), prev.v.data(), prev.bg.data(), prev.ba.data()}) {
          problem.SetParameterBlockConstant(x);
        }
      }
    } else if (added < 3) {
      report.rounds = round;
      break;  // too few inliers for a pose (each gives 2 rows): keep the initial guess
    }

    ceres::Solver::Options so;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = o.max_iterations;
    so.max_solver_time_in_seconds = o.max_solver_time_s;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) throw Error("motion-only BA failed: " + summary.message);
    if (round == 0) report.initial_cost = summary.initial_cost;
    report.final_cost = summary.final_cost;
    report.iterations += static_cast<int>(summary.iterations.size());
    report.solve_time_s += summary.total_time_in_seconds;
    report.converged = summary.termination_type == ceres::CONVERGENCE;
    report.rounds = round + 1;
    classify();

    if (round + 1 == o.rounds) {
      // Information at the solution: J^T J over the free blocks, previous state marginalised.
      std::vector<double*> blocks;
      if (with_imu && previous_free) {
        blocks = {prev.pose.data(), prev.v.data(), prev.bg.data(), prev.ba.data()};
      }
      blocks.push_back(cur.pose.data());
      if (with_imu) {
        blocks.push_back(cur.v.data());
        blocks.push_back(cur.bg.data());
        blocks.push_back(cur.ba.data());
      }
      ceres::Problem::EvaluateOptions eo;
      eo.parameter_blocks = blocks;
      ceres::CRSMatrix crs;
      problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
      for (int r = 0; r < crs.num_rows; ++r) {
        for (int idx = crs.rows[r]; idx < crs.rows[r + 1]; ++idx)
          J(r, crs.cols[idx]) = crs.values[idx];
      }
      const Eigen::MatrixXd H = J.transpose() * J;
      const int n_cur = with_imu ? 15 : 6;
      if (H.rows() == n_cur) {
        report.information = H;
      } else {
        const Eigen::MatrixXd Hpp = H.topLeftCorner(15, 15);
        const Eigen::MatrixXd Hpc = H.topRightCorner(15, n_cur);
        const Eigen::MatrixXd Hcc = H.bottomRightCorner(n_cur, n_cur);
        report.information = Hcc - Hpc.transpose() * Hpp.ldlt().solve(Hpc);
      }
      report.information = 0.5 * (report.information + report.information.transpose()).eval();
    }
  }

  cur.write(&p->frame);
  if (with_imu && previous_free) prev.write(&*p->previous);
  for (std::size_t i = 0; i < no; ++i) report.num_inliers += report.outlier[i] ? 0 : 1;
  return report;
}

}  // namespace geoflow
