// Square-root information matrices for whitening residuals: S with S^T S = Λ, from an
// information matrix or from a covariance, checked for symmetry and positive definiteness.
#pragma once

#include <Eigen/Core>

namespace geoflow {

// Upper-triangular S with S^T S = information (Cholesky). Throws geoflow::Error when the
// matrix is not finite, symmetric and positive definite.
template <int N>
Eigen::Matrix<double, N, N> sqrt_information(const Eigen::Matrix<double, N, N>& information);

// S with S^T S = covariance^-1 (LLT of the inverse covariance). Throws geoflow::Error as above.
template <int N>
Eigen::Matrix<double, N, N> sqrt_information_from_covariance(
    const Eigen::Matrix<double, N, N>& covariance);

}  // namespace geoflow
