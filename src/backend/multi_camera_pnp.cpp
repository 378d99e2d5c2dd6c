#include "backend/multi_camera_pnp.h"

// OpenGV's headers are Eigen-heavy templates; keep any of their warnings out of -Werror.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/absolute_pose/NoncentralAbsoluteAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

using SacProblem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;

// P3P / GP3P draw 3 points for the solutions and a 4th to choose among them.
constexpr int kSampleSize = 4;

// Replaces OpenGV's clock-seeded generator (a public member of its SampleConsensusProblem)
// with one that follows our seed.
void seed_problem(SacProblem* problem, uint64_t seed) {
  auto state = std::make_shared<std::mt19937_64>(seed);
  auto dist = std::make_shared<std::uniform_int_distribution<int>>(0, std::numeric_limits<int>::max());
  problem->rng_gen_ = std::make_shared<std::function<int()>>([state, dist]() { return (*dist)(*state); });
}

// RANSAC + refinement on an adapter; fills pose (viewpoint -> world) and inlier indices.
bool run_ransac(opengv::absolute_pose::AbsoluteAdapterBase& adapter, SacProblem::algorithm_t algorithm,
                const MultiCameraPnpOptions& o, opengv::transformation_t* pose, std::vector<int>* inliers,
                int* iterations) {
  auto problem = std::make_shared<SacProblem>(adapter, algorithm, /*randomSeed=*/false);
  seed_problem(problem.get(), o.seed);
  opengv::sac::Ransac<SacProblem> ransac(o.max_iterations, 1.0 - std::cos(o.max_angle_rad), o.probability);
  ransac.sac_model_ = problem;
  const bool found = ransac.computeModel(0);
  *iterations = ransac.iterations_;
  if (!found) return false;
  *pose = ransac.model_coefficients_;
  *inliers = ransac.inliers_;
  for (int round = 0; round < o.refinement_rounds; ++round) {
    if (static_cast<int>(inliers->size()) < kSampleSize) break;
    opengv::transformation_t refined;
    problem->optimizeModelCoefficients(*inliers, *pose, refined);
    if (!refined.allFinite()) break;
    std::vector<int> reselected;
    problem->selectWithinDistance(refined, ransac.threshold_, reselected);
    // A refinement that loses support is not taken (it drifted towards outliers).
    if (reselected.size() < inliers->size()) break;
    *pose = refined;
    const bool same = reselected == *inliers;
    *inliers = std::move(reselected);
    if (same) break;
  }
  return true;
}

}  // namespace

MultiCameraPnpResult solve_multi_camera_pnp(const std::vector<SE3>& T_b_c,
                                            const std::vector<PnpCorrespondence>& cs,
                                            const MultiCameraPnpOptions& o) {
  if (!(o.max_angle_rad > 0.0) || o.max_iterations < 1 || !(o.probability > 0.0 && o.probability < 1.0)) {
    throw Error("multi-camera PnP: max_angle_rad must be > 0, max_iterations >= 1, probability in (0, 1)");
  }
  std::set<int> cameras;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const PnpCorrespondence& c = cs[i];
    if (c.camera < 0 || c.camera >= static_cast<int>(T_b_c.size())) {
      throw Error("multi-camera PnP: correspondence " + std::to_string(i) + " names camera " +
                  std::to_string(c.camera) + " of a rig with " + std::to_string(T_b_c.size()));
    }
    if (!c.P_w.allFinite() || !c.bearing_c.allFinite() || std::abs(c.bearing_c.norm() - 1.0) > 1e-6) {
      throw Error("multi-camera PnP: correspondence " + std::to_string(i) +
                  " has a non-finite point or a bearing that is not unit length");
    }
    cameras.insert(c.camera);
  }
  MultiCameraPnpResult result;
  result.inlier.assign(cs.size(), false);
  result.inliers_per_camera.assign(T_b_c.size(), 0);
  if (static_cast<int>(cs.size()) < kSampleSize) {
    result.message =
        "too few correspondences (" + std::to_string(cs.size()) + " < " + std::to_string(kSampleSize) + ")";
    return result;
  }

  opengv::bearingVectors_t bearings;
  opengv::points_t points;
  bearings.reserve(cs.size());
  points.reserve(cs.size());
  for (const PnpCorrespondence& c : cs) {
    bearings.push_back(c.bearing_c);
    points.push_back(c.P_w);
  }
  opengv::transformation_t pose;
  std::vector<int> inliers;
  bool found = false;
  if (cameras.size() == 1) {
    // Central case: one camera; solve T_w_c and move to the body.
    result.central = true;
    opengv::absolute_pose::CentralAbsoluteAdapter adapter(bearings, points);
    found = run_ransac(adapter, SacProblem::KNEIP, o, &pose, &inliers, &result.iterations);
  } else {
    std::vector<int> cam_of(cs.size());
    for (std::size_t i = 0; i < cs.size(); ++i) cam_of[i] = cs[i].camera;
    opengv::translations_t offsets;
    opengv::rotations_t rotations;
    for (const SE3& T : T_b_c) {
      offsets.push_back(T.translation());
      rotations.push_back(T.rotation());
    }
    opengv::absolute_pose::NoncentralAbsoluteAdapter adapter(bearings, cam_of, points, offsets, rotations);
    found = run_ransac(adapter, SacProblem::GP3P, o, &pose, &inliers, &result.iterations);
  }
  if (!found || !pose.allFinite()) {
    result.message = "RANSAC found no hypothesis";
    return result;
  }
  SE3 T_w_v(Eigen::Matrix3d(pose.block<3, 3>(0, 0)), Eigen::Vector3d(pose.col(3)));
  result.T_w_b = result.central ? T_w_v * T_b_c[static_cast<std::size_t>(*cameras.begin())].inverse() : T_w_v;
  for (int i : inliers) {
    result.inlier[static_cast<std::size_t>(i)] = true;
    ++result.inliers_per_camera[static_cast<std::size_t>(cs[static_cast<std::size_t>(i)].camera)];
  }
  result.num_inliers = static_cast<int>(inliers.size());
  if (result.num_inliers < std::max(o.min_inliers, kSampleSize)) {
    result.message = "only " + std::to_string(result.num_inliers) + " inliers (< " +
                     std::to_string(std::max(o.min_inliers, kSampleSize)) + ")";
    return result;
  }
  result.success = true;
  return result;
}

MultiCameraPnpResult solve_multi_camera_pnp(const Rig& rig, const std::vector<PnpCorrespondence>& cs,
                                            const MultiCameraPnpOptions& o) {
  std::vector<SE3> T_b_c;
  for (std::size_t k = 0; k < rig.size(); ++k) T_b_c.push_back(rig.T_b_c(k));
  return solve_multi_camera_pnp(T_b_c, cs, o);
}

}  // namespace geoflow
