// r3 of the paper and the pose-graph edges: the 6-DoF relative-pose residual
// log(T_ij_meas^-1 T_i^-1 T_j) whitened by a 6x6 information matrix (GICP or odometry).
#pragma once

#include <ceres/sized_cost_function.h>

#include "geometry/se3.h"

namespace geoflow {

// Parameter blocks: pose i (7), pose j (7), both SE3Manifold. The residual is
// S log(T_ij_meas^-1 T_i^-1 T_j) with tangent order [rho; phi].
class RelativePoseFactor final : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  RelativePoseFactor(const SE3& T_i_j_measured, const Matrix6d& information);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  SE3 T_j_i_measured_;  // inverse of the measurement, kept to avoid one inverse per evaluation
  Matrix6d sqrt_info_;
};

}  // namespace geoflow
