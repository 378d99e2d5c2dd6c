// Sim(3) group operations on geometry's Sim3Transform (p_target = s R p_source + t): composition,
// inverse, and the retraction x ⊞ δ / local coordinates y ⊟ x that Sim(3) loop closing uses.
#pragma once

#include <Eigen/Core>

#include "geometry/se3.h"
#include "geometry/umeyama.h"

namespace geoflow {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Matrix7d = Eigen::Matrix<double, 7, 7>;

inline Sim3Transform sim3_from_se3(const SE3& T, double scale = 1.0) { return {T, scale}; }

// (a ∘ b)(p) = a(b(p)).
Sim3Transform compose(const Sim3Transform& a, const Sim3Transform& b);
Sim3Transform inverse(const Sim3Transform& a);

// Tangent vectors δ = [rho; phi; sigma] (translation, rotation vector, log of the scale).
// x ⊞ δ = x ∘ D(δ) with D(δ)(p) = e^sigma Exp(phi) p + rho: a retraction (not the group's exact
// exponential, which couples rho with phi and sigma), so Ceres can step on it; y ⊟ x is its
// exact inverse: [t; Log(R); log s] of x^-1 ∘ y.
Sim3Transform sim3_boxplus(const Sim3Transform& x, const Vector7d& delta);
Vector7d sim3_boxminus(const Sim3Transform& x, const Sim3Transform& y);

}  // namespace geoflow
