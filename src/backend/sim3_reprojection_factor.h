// Reprojection through a Sim(3) between two keyframes' body frames (monocular loop closing): a
// point of keyframe 1 mapped by S_2_1 into keyframe 2's camera, or one of keyframe 2 by S_2_1^-1.
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "backend/reprojection_factor.h"
#include "backend/sim3_algebra.h"
#include "camera/rig.h"

namespace geoflow {

enum class Sim3Transfer {
  kForward,  // P is keyframe 1's (body frame); seen by keyframe 2 at S_2_1 P
  kInverse,  // P is keyframe 2's; seen by keyframe 1 at S_2_1^-1 P
};

// Where the observing keyframe's body frame has the point.
Eigen::Vector3d sim3_transfer(const Sim3Transform& S_2_1, const Eigen::Vector3d& P,
                              Sim3Transfer direction);

// Residual (m.uv - h_k(I, X)) / m.sigma_px with X = sim3_transfer(S_2_1, P, direction), camera
// m.camera of the rig, in the observing keyframe's body frame. Parameter block: S_2_1 (8,
// Sim3Manifold). A point the camera model rejects gives kInvalidProjectionResidual with zero
// Jacobians (as ReprojectionFactor). The rig must outlive the factor.
class Sim3ReprojectionFactor final : public ceres::SizedCostFunction<2, 8> {
 public:
  Sim3ReprojectionFactor(const Rig& rig, const ReprojectionMeasurement& m, const Eigen::Vector3d& P,
                         Sim3Transfer direction)
      : rig_(rig), m_(m), P_(P), direction_(direction) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Rig& rig_;
  ReprojectionMeasurement m_;
  Eigen::Vector3d P_;
  Sim3Transfer direction_;
};

}  // namespace geoflow
