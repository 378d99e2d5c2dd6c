// Test helper: compares a cost function's analytic Jacobians with central differences, both in
// the tangent space (through each block's manifold Plus) and in the ambient space.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <vector>

namespace geoflow::test {

struct JacobianErrors {
  double tangent = 0.0;  // max |analytic - numeric| over all tangent-space entries
  double ambient = 0.0;  // same for the ambient-space Jacobians
  double scale = 0.0;    // max |analytic tangent entry| (for relative thresholds)
};

// blocks: the parameter values; manifolds: one per block (nullptr = Euclidean).
inline JacobianErrors check_jacobians(const ceres::CostFunction& f,
                                      const std::vector<std::vector<double>>& blocks,
                                      const std::vector<const ceres::Manifold*>& manifolds,
                                      double step = 1e-6) {
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const int nr = f.num_residuals();
  const std::size_t nb = blocks.size();
  auto evaluate = [&](const std::vector<std::vector<double>>& x, Eigen::VectorXd* r,
                      std::vector<RowMatrix>* J) {
    std::vector<const double*> params(nb);
    for (std::size_t b = 0; b < nb; ++b) params[b] = x[b].data();
    r->resize(nr);
    std::vector<double*> jac(nb, nullptr);
    if (J) {
      J->resize(nb);
      for (std::size_t b = 0; b < nb; ++b) {
        (*J)[b].resize(nr, static_cast<int>(x[b].size()));
        jac[b] = (*J)[b].data();
      }
    }
    return f.Evaluate(params.data(), r->data(), J ? jac.data() : nullptr);
  };

  JacobianErrors err;
  Eigen::VectorXd r0;
  std::vector<RowMatrix> J_amb;
  if (!evaluate(blocks, &r0, &J_amb)) {
    err.tangent = err.ambient = 1e300;
    return err;
  }
  for (std::size_t b = 0; b < nb; ++b) {
    const int na = static_cast<int>(blocks[b].size());
    const ceres::Manifold* m = manifolds[b];
    const int nt = m ? m->TangentSize() : na;
    RowMatrix P = RowMatrix::Identity(na, nt);
    if (m) m->PlusJacobian(blocks[b].data(), P.data());
    const RowMatrix J_tan = J_amb[b] * P;
    err.scale = std::max(err.scale, J_tan.cwiseAbs().maxCoeff());
    for (int k = 0; k < nt; ++k) {
      std::vector<std::vector<double>> xp = blocks, xm = blocks;
      Eigen::VectorXd d = Eigen::VectorXd::Zero(nt);
      d(k) = step;
      if (m) {
        m->Plus(blocks[b].data(), d.data(), xp[b].data());
        d(k) = -step;
        m->Plus(blocks[b].data(), d.data(), xm[b].data());
      } else {
        xp[b][k] += step;
        xm[b][k] -= step;
      }
      Eigen::VectorXd rp, rm;
      if (!evaluate(xp, &rp, nullptr) || !evaluate(xm, &rm, nullptr)) {
        err.tangent = 1e300;
        continue;
      }
      const Eigen::VectorXd col = (rp - rm) / (2.0 * step);
      err.tangent = std::max(err.tangent, (col - J_tan.col(k)).cwiseAbs().maxCoeff());
    }
    for (int k = 0; k < na; ++k) {
      std::vector<std::vector<double>> xp = blocks, xm = blocks;
      xp[b][k] += step;
      xm[b][k] -= step;
      Eigen::VectorXd rp, rm;
      if (!evaluate(xp, &rp, nullptr) || !evaluate(xm, &rm, nullptr)) {
        err.ambient = 1e300;
        continue;
      }
      const Eigen::VectorXd col = (rp - rm) / (2.0 * step);
      err.ambient = std::max(err.ambient, (col - J_amb[b].col(k)).cwiseAbs().maxCoeff());
    }
  }
  return err;
}

}  // namespace geoflow::test
