// r2 of the paper: multi-camera reprojection residuals (uv_meas - h_k(T_w_b, P_w)) / sigma with
// analytic Jacobians; variants with an RGB-D depth row and with a fixed point (motion-only BA).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "camera/rig.h"
#include "geometry/se3.h"

namespace geoflow {

// One observation of a landmark by camera `camera` of the rig. sigma_px is the pixel standard
// deviation (sigma0 * scale_factor^octave). depth > 0 adds the row (depth - z_c) / sigma_depth
// where z_c is the point's z in the camera frame (RGB-D depth is along the optical axis).
struct ReprojectionMeasurement {
  int camera = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double sigma_px = 1.0;
  double depth = 0.0;
  double sigma_depth = 1.0;
};

// Pixel sigma of a keypoint detected at pyramid level `octave`.
double pixel_sigma(double sigma0, double scale_factor, int octave);

// Whitened residual (2 rows, or 3 with depth when with_depth) and its tangent-space Jacobians
// with respect to the right perturbation of T_w_b and to P_w. Returns false where the camera
// model rejects the point (behind it, outside its field of view).
bool reprojection_residual(const Rig& rig, const ReprojectionMeasurement& m, bool with_depth,
                           const SE3& T_w_b, const Eigen::Vector3d& P_w, double* residual,
                           Eigen::Matrix<double, 3, 6>* J_pose,
                           Eigen::Matrix<double, 3, 3>* J_point);

// True when camera k projects P_w and the point is at least margin_rad inside the model's
// field of view (max_half_fov). The problems use it to decide which observations take part: a
// point right at a fisheye's rim would flip in and out of the valid region between steps.
bool inside_field_of_view(const Rig& rig, int camera, const SE3& T_w_b, const Eigen::Vector3d& P_w,
                          double margin_rad);

// Whitened value of each pixel row of a factor whose point the camera model rejects (behind the
// camera, beyond its field of view), with zero Jacobians. Ceres rejects a whole step when any
// residual fails to evaluate, so one point leaving the field of view would stall the solver;
// this constant instead costs more than any inlier (so LM does not gain by pushing points out
// of view) and the problems flag such observations as outliers after the round.
constexpr double kInvalidProjectionResidual = 30.0;

// Parameter blocks: pose (7, SE3Manifold), point P_w (3).
// The rig must outlive the factor (it is held by reference: one rig serves every factor).
class ReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionFactor(const Rig& rig, const ReprojectionMeasurement& m) : rig_(rig), m_(m) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Rig& rig_;
  ReprojectionMeasurement m_;
};

// As ReprojectionFactor with the third (depth) row; m.depth must be > 0.
class ReprojectionDepthFactor final : public ceres::SizedCostFunction<3, 7, 3> {
 public:
  ReprojectionDepthFactor(const Rig& rig, const ReprojectionMeasurement& m);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Rig& rig_;
  ReprojectionMeasurement m_;
};

// Motion-only BA: the point is a constant of the factor. Parameter block: pose (7).
class FixedPointReprojectionFactor final : public ceres::SizedCostFunction<2, 7> {
 public:
  FixedPointReprojectionFactor(const Rig& rig, const ReprojectionMeasurement& m,
                               const Eigen::Vector3d& P_w)
      : rig_(rig), m_(m), P_w_(P_w) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Rig& rig_;
  ReprojectionMeasurement m_;
  Eigen::Vector3d P_w_;
};

// Motion-only BA with a depth row; m.depth must be > 0.
class FixedPointReprojectionDepthFactor final : public ceres::SizedCostFunction<3, 7> {
 public:
  FixedPointReprojectionDepthFactor(const Rig& rig, const ReprojectionMeasurement& m,
                                    const Eigen::Vector3d& P_w);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Rig& rig_;
  ReprojectionMeasurement m_;
  Eigen::Vector3d P_w_;
};

}  // namespace geoflow
