// The 7-DoF (Sim(3)) pose-graph edge for monocular visual-only loop correction: relative pose
// and relative scale between two keyframes, so a loop can remove scale drift (ORB-SLAM's idea).
#pragma once

#include <ceres/cost_function.h>

#include "backend/sim3_algebra.h"

namespace geoflow {

// Nodes are S_w_i (keyframe body -> world, with the keyframe's scale: p_w = s_i R_i p_i + t_i) in
// the 8-double layout of sim3_manifold.h. The residual is L [t; Log(R); log s] of
// E = S_i_j_measured^-1 ∘ S_w_i^-1 ∘ S_w_j, whitened by the information blockdiag(information
// (6x6, order rho, phi), scale_information). Jacobians by Ceres's automatic differentiation.
// Throws Error for an information that is not symmetric positive definite.
ceres::CostFunction* make_sim3_pose_graph_factor(const Sim3Transform& S_i_j_measured,
                                                 const Matrix6d& information,
                                                 double scale_information);

}  // namespace geoflow
