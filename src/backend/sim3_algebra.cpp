#include "backend/sim3_algebra.h"

#include <cmath>

#include "geometry/so3.h"

namespace geoflow {

Sim3Transform compose(const Sim3Transform& a, const Sim3Transform& b) {
  const SE3& A = a.T_target_source;
  const SE3& B = b.T_target_source;
  return {SE3(A.quaternion() * B.quaternion(),
              a.scale * (A.quaternion() * B.translation()) + A.translation()),
          a.scale * b.scale};
}

Sim3Transform inverse(const Sim3Transform& a) {
  const Eigen::Quaterniond q_inv = a.T_target_source.quaternion().conjugate();
  return {SE3(q_inv, -(q_inv * a.T_target_source.translation()) / a.scale), 1.0 / a.scale};
}

Sim3Transform sim3_boxplus(const Sim3Transform& x, const Vector7d& delta) {
  const Sim3Transform d{SE3(so3_exp_quat(delta.segment<3>(3)), delta.head<3>()),
                        std::exp(delta(6))};
  return compose(x, d);
}

Vector7d sim3_boxminus(const Sim3Transform& x, const Sim3Transform& y) {
  const Sim3Transform e = compose(inverse(x), y);
  Vector7d d;
  d.head<3>() = e.T_target_source.translation();
  d.segment<3>(3) = so3_log(e.T_target_source.quaternion());
  d(6) = std::log(e.scale);
  return d;
}

}  // namespace geoflow
