#include "backend/information.h"

#include <Eigen/Cholesky>

#include "common/error.h"

namespace geoflow {
namespace {

template <int N>
void require_symmetric(const Eigen::Matrix<double, N, N>& M, const char* what) {
  if (!M.allFinite() || !M.isApprox(M.transpose(), 1e-9)) {
    throw Error(std::string(what) + " is not finite and symmetric");
  }
}

}  // namespace

template <int N>
Eigen::Matrix<double, N, N> sqrt_information(const Eigen::Matrix<double, N, N>& information) {
  require_symmetric<N>(information, "information matrix");
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(information);
  if (llt.info() != Eigen::Success) throw Error("information matrix is not positive definite");
  return llt.matrixU();
}

template <int N>
Eigen::Matrix<double, N, N> sqrt_information_from_covariance(
    const Eigen::Matrix<double, N, N>& covariance) {
  require_symmetric<N>(covariance, "covariance matrix");
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(covariance);
  if (llt.info() != Eigen::Success) throw Error("covariance matrix is not positive definite");
  Eigen::Matrix<double, N, N> information = llt.solve(Eigen::Matrix<double, N, N>::Identity());
  information = 0.5 * (information + information.transpose()).eval();
  return sqrt_information<N>(information);
}

#define GEOFLOW_INSTANTIATE_SQRT_INFORMATION(N)                                                 \
  template Eigen::Matrix<double, N, N> sqrt_information<N>(const Eigen::Matrix<double, N, N>&); \
  template Eigen::Matrix<double, N, N> sqrt_information_from_covariance<N>(                     \
      const Eigen::Matrix<double, N, N>&);

GEOFLOW_INSTANTIATE_SQRT_INFORMATION(1)
GEOFLOW_INSTANTIATE_SQRT_INFORMATION(2)
GEOFLOW_INSTANTIATE_SQRT_INFORMATION(3)
GEOFLOW_INSTANTIATE_SQRT_INFORMATION(4)
GEOFLOW_INSTANTIATE_SQRT_INFORMATION(6)
GEOFLOW_INSTANTIATE_SQRT_INFORMATION(9)
GEOFLOW_INSTANTIATE_SQRT_INFORMATION(15)
#undef GEOFLOW_INSTANTIATE_SQRT_INFORMATION

}  // namespace geoflow
