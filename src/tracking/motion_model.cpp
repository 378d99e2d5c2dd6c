#include "tracking/motion_model.h"

#include "geometry/so3.h"
#include "imu/imu_interpolation.h"

namespace geoflow {

SE3 constant_velocity_prediction(const SE3& T_w_b_before, int64_t t_before_ns,
                                 const SE3& T_w_b_last, int64_t t_last_ns, int64_t t_now_ns) {
  if (t_last_ns <= t_before_ns) return T_w_b_last;
  const double ratio =
      static_cast<double>(t_now_ns - t_last_ns) / static_cast<double>(t_last_ns - t_before_ns);
  const Vector6d xi = (T_w_b_before.inverse() * T_w_b_last).log();
  return T_w_b_last * SE3::exp(xi * ratio);
}

Eigen::Vector3d constant_velocity_estimate(const SE3& T_w_b_before, int64_t t_before_ns,
                                           const SE3& T_w_b_last, int64_t t_last_ns) {
  if (t_last_ns <= t_before_ns) return Eigen::Vector3d::Zero();
  return (T_w_b_last.translation() - T_w_b_before.translation()) /
         (1e-9 * static_cast<double>(t_last_ns - t_before_ns));
}

Eigen::Matrix3d gyro_rotation(const ImuSamples& samples, int64_t t_start_ns, int64_t t_end_ns,
                              const Eigen::Vector3d& b_g) {
  if (t_end_ns <= t_start_ns) return Eigen::Matrix3d::Identity();
  const ImuSamples m = imu_measurements_between(samples, t_start_ns, t_end_ns);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (std::size_t i = 0; i + 1 < m.size(); ++i) {
    const double dt = 1e-9 * static_cast<double>(m[i + 1].t_ns - m[i].t_ns);
    const Eigen::Vector3d w = 0.5 * (m[i].gyro + m[i + 1].gyro) - b_g;
    R = R * so3_exp(w * dt);
  }
  return R;
}

}  // namespace geoflow
