#include "loop/sim3_solver.h"

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "backend/reprojection_factor.h"
#include "backend/sim3_manifold.h"
#include "backend/sim3_reprojection_factor.h"
#include "common/error.h"

namespace geoflow {
namespace {

constexpr double kRansacConfidence = 0.999;

void validate(const Rig& rig, const std::vector<Sim3Correspondence>& cs, const Sim3SolverOptions& o) {
  if (o.max_iterations < 1 || o.min_inliers < 3 || !(o.threshold_px > 0.0) || !(o.scale_factor >= 1.0)) {
    throw Error("Sim(3) solver: max_iterations >= 1, min_inliers >= 3, threshold_px > 0 and scale_factor >= 1 needed");
  }
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const Sim3Correspondence& c = cs[i];
    for (int camera : {c.camera_1, c.camera_2}) {
      if (camera < 0 || static_cast<std::size_t>(camera) >= rig.size()) {
        throw Error("Sim(3) solver: correspondence " + std::to_string(i) + " names camera " + std::to_string(camera) +
                    " of a " + std::to_string(rig.size()) + "-camera rig");
      }
    }
    if (!c.P_1.allFinite() || !c.P_2.allFinite() || !c.uv_1.allFinite() || !c.uv_2.allFinite()) {
      throw Error("Sim(3) solver: correspondence " + std::to_string(i) + " has a value that is not finite");
    }
  }
}

ReprojectionMeasurement measurement(int camera, const Eigen::Vector2d& uv, int octave, const Sim3SolverOptions& o) {
  ReprojectionMeasurement m;
  m.camera = camera;
  m.uv = uv;
  m.sigma_px = pixel_sigma(1.0, o.scale_factor, octave);
  return m;
}

// Whitened squared reprojection errors of P_1 in keyframe 2 and of P_2 in keyframe 1; false
// where a camera rejects the transferred point.
bool transfer_errors(const Rig& rig, const Sim3Correspondence& c, const Sim3Transform& S, const Sim3Transform& S_inv,
                     const Sim3SolverOptions& o, double* chi_1, double* chi_2) {
  Eigen::Vector2d uv;
  if (!rig.project(static_cast<std::size_t>(c.camera_2), SE3(), S.apply(c.P_1), &uv)) return false;
  *chi_2 = ((uv - c.uv_2) / pixel_sigma(1.0, o.scale_factor, c.octave_2)).squaredNorm();
  if (!rig.project(static_cast<std::size_t>(c.camera_1), SE3(), S_inv.apply(c.P_2), &uv)) return false;
  *chi_1 = ((uv - c.uv_1) / pixel_sigma(1.0, o.scale_factor, c.octave_1)).squaredNorm();
  return true;
}

int count_inliers(const Rig& rig, const std::vector<Sim3Correspondence>& cs, const Sim3Transform& S,
                  const Sim3SolverOptions& o, std::vector<bool>* inlier, double* rms_px) {
  const Sim3Transform S_inv = inverse(S);
  const double bound = o.threshold_px * o.threshold_px;
  inlier->assign(cs.size(), false);
  int n = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    double chi_1 = 0.0, chi_2 = 0.0;
    if (!transfer_errors(rig, cs[i], S, S_inv, o, &chi_1, &chi_2) || chi_1 > bound || chi_2 > bound) continue;
    (*inlier)[i] = true;
    ++n;
    sum += chi_1 + chi_2;
  }
  if (rms_px) *rms_px = n > 0 ? std::sqrt(sum / (2.0 * n)) : 0.0;
  return n;
}

// Least-squares Sim(3) of the reprojection errors, both directions, Huber beyond the inlier bound.
Sim3Transform refine(const Rig& rig, const std::vector<Sim3Correspondence>& cs, const std::vector<bool>& inlier,
                     const Sim3Transform& S0, const Sim3SolverOptions& o) {
  Sim3Params x = sim3_to_params(S0);
  Sim3Manifold manifold;
  ceres::HuberLoss huber(o.threshold_px);
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  problem.AddParameterBlock(x.data(), kSim3ParamSize, &manifold);
  for (std::size_t i = 0; i < cs.size(); ++i) {
    if (!inlier[i]) continue;
    const Sim3Correspondence& c = cs[i];
    problem.AddResidualBlock(
        new Sim3ReprojectionFactor(rig, measurement(c.camera_2, c.uv_2, c.octave_2, o), c.P_1, Sim3Transfer::kForward),
        &huber, x.data());
    problem.AddResidualBlock(
        new Sim3ReprojectionFactor(rig, measurement(c.camera_1, c.uv_1, c.octave_1, o), c.P_2, Sim3Transfer::kInverse),
        &huber, x.data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.refine_iterations;
  so.max_solver_time_in_seconds = o.max_solver_time_s;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return S0;
  return sim3_from_params(x.data());
}

// Umeyama on the given subset; false where it is degenerate (collinear or coincident points).
bool fit(const std::vector<Sim3Correspondence>& cs, const std::vector<std::size_t>& subset, Sim3Transform* S) {
  std::vector<Eigen::Vector3d> source, target;
  for (std::size_t i : subset) {
    source.push_back(cs[i].P_1);
    target.push_back(cs[i].P_2);
  }
  try {
    *S = align_umeyama(source, target, true).transform;
  } catch (const Error&) {
    return false;
  }
  return true;
}

std::vector<std::size_t> indices_of(const std::vector<bool>& mask) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) out.push_back(i);
  }
  return out;
}

}  // namespace

Sim3SolverResult solve_sim3(const Rig& rig, const std::vector<Sim3Correspondence>& cs, const Sim3SolverOptions& o) {
  validate(rig, cs, o);
  Sim3SolverResult out;
  out.inlier.assign(cs.size(), false);
  if (cs.size() < 3) {
    out.message = "only " + std::to_string(cs.size()) + " correspondences (3 needed)";
    return out;
  }

  // RANSAC over minimal sets of three, stopping once the best model is found with 99.9%.
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, cs.size() - 1);
  int best = 0;
  Sim3Transform best_S;
  std::vector<bool> mask;
  double needed = o.max_iterations;
  while (out.iterations < o.max_iterations && out.iterations < needed) {
    ++out.iterations;
    std::vector<std::size_t> sample;
    while (sample.size() < 3) {
      const std::size_t i = pick(rng);
      if (std::find(sample.begin(), sample.end(), i) == sample.end()) sample.push_back(i);
    }
    Sim3Transform S;
    if (!fit(cs, sample, &S)) continue;
    const int n = count_inliers(rig, cs, S, o, &mask, nullptr);
    if (n <= best) continue;
    best = n;
    best_S = S;
    const double w = static_cast<double>(n) / static_cast<double>(cs.size());
    needed = w >= 1.0 ? 0.0 : std::log(1.0 - kRansacConfidence) / std::log(1.0 - w * w * w);
  }
  if (best < 3) {
    out.message = "no minimal set gave a model with 3 inliers (degenerate: collinear or coincident points?)";
    return out;
  }

  // Least squares on the inliers in 3-D, then on their reprojection errors, re-selecting inliers.
  Sim3Transform S = best_S;
  std::vector<bool> inlier;
  count_inliers(rig, cs, S, o, &inlier, nullptr);
  Sim3Transform S_fit;
  if (fit(cs, indices_of(inlier), &S_fit) && count_inliers(rig, cs, S_fit, o, &mask, nullptr) >= best) {
    S = S_fit;
    inlier = mask;
  }
  if (o.refine) {
    for (int round = 0; round < 2; ++round) {
      S = refine(rig, cs, inlier, S, o);
      count_inliers(rig, cs, S, o, &inlier, nullptr);
    }
  }
  out.S_2_1 = S;
  out.num_inliers = count_inliers(rig, cs, S, o, &out.inlier, &out.rms_error_px);
  if (out.num_inliers < o.min_inliers) {
    out.message = "only " + std::to_string(out.num_inliers) + " inliers (< " + std::to_string(o.min_inliers) + ")";
    return out;
  }
  // A line of inliers leaves the rotation about it free, whatever the RANSAC found.
  if (!fit(cs, indices_of(out.inlier), &S_fit)) {
    out.message = "the inliers are collinear or coincident";
    return out;
  }
  out.success = true;
  return out;
}

}  // namespace geoflow
