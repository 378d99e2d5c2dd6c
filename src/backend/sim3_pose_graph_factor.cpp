#include "backend/sim3_pose_graph_factor.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>

#include "backend/information.h"
#include "backend/sim3_manifold.h"
#include "common/error.h"

namespace geoflow {
namespace {

// A Sim(3) on any scalar type (double or a Ceres Jet), the scale kept as its logarithm.
template <typename T>
struct Sim3Of {
  Eigen::Quaternion<T> q;
  Eigen::Matrix<T, 3, 1> t;
  T log_s;

  static Sim3Of from_params(const T* x) {
    Sim3Of S;
    S.t = Eigen::Matrix<T, 3, 1>(x[0], x[1], x[2]);
    S.q = Eigen::Quaternion<T>(x[6], x[3], x[4], x[5]).normalized();
    S.log_s = x[7];
    return S;
  }
  Sim3Of inverse() const {
    Sim3Of S;
    S.q = q.conjugate();
    S.t = -(S.q * t) * exp(-log_s);
    S.log_s = -log_s;
    return S;
  }
  Sim3Of operator*(const Sim3Of& b) const {
    Sim3Of S;
    S.q = q * b.q;
    S.t = exp(log_s) * (q * b.t) + t;
    S.log_s = log_s + b.log_s;
    return S;
  }
};

class Sim3EdgeResidual {
 public:
  Sim3EdgeResidual(const Sim3Transform& S_i_j_measured, const Matrix6d& information,
                   double scale_information) {
    if (!(scale_information > 0.0) || !std::isfinite(scale_information)) {
      throw Error("Sim(3) pose-graph edge: scale information must be finite and > 0");
    }
    sqrt_info_.setZero();
    sqrt_info_.topLeftCorner<6, 6>() = sqrt_information<6>(information);
    sqrt_info_(6, 6) = std::sqrt(scale_information);
    const Sim3Params p = sim3_to_params(inverse(S_i_j_measured));
    for (int k = 0; k < kSim3ParamSize; ++k) measured_inverse_[k] = p(k);
  }

  template <typename T>
  bool operator()(const T* x_i, const T* x_j, T* residual) const {
    T m[kSim3ParamSize];
    for (int k = 0; k < kSim3ParamSize; ++k) m[k] = T(measured_inverse_[k]);
    const Sim3Of<T> E = Sim3Of<T>::from_params(m) *
                        (Sim3Of<T>::from_params(x_i).inverse() * Sim3Of<T>::from_params(x_j));
    Eigen::Matrix<T, 7, 1> e;
    e.template head<3>() = E.t;
    const T q_wxyz[4] = {E.q.w(), E.q.x(), E.q.y(), E.q.z()};
    T phi[3];
    ceres::QuaternionToAngleAxis(q_wxyz, phi);
    e(3) = phi[0];
    e(4) = phi[1];
    e(5) = phi[2];
    e(6) = E.log_s;
    Eigen::Map<Eigen::Matrix<T, 7, 1>> r(residual);
    r = sqrt_info_.cast<T>() * e;
    return true;
  }

 private:
  double measured_inverse_[kSim3ParamSize];
  Matrix7d sqrt_info_;
};

}  // namespace

ceres::CostFunction* make_sim3_pose_graph_factor(const Sim3Transform& S_i_j_measured,
                                                 const Matrix6d& information,
                                                 double scale_information) {
  return new ceres::AutoDiffCostFunction<Sim3EdgeResidual, 7, kSim3ParamSize, kSim3ParamSize>(
      new Sim3EdgeResidual(S_i_j_measured, information, scale_information));
}

}  // namespace geoflow
