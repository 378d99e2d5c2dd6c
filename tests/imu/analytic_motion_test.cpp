// Checks the test helper itself: its closed-form derivatives agree with its pose.
#include "imu/analytic_motion.h"

#include <gtest/gtest.h>

#include "geometry/so3.h"

namespace geoflow::test {
namespace {

void expect_consistent(const AnalyticMotion& m, double t) {
  const double h = 1e-5;
  const MotionState s = m.at(t), sp = m.at(t + h), sm = m.at(t - h);
  const Eigen::Vector3d v_num = (sp.T_w_b.translation() - sm.T_w_b.translation()) / (2 * h);
  const Eigen::Vector3d a_num = (sp.v_w - sm.v_w) / (2 * h);
  const Eigen::Vector3d w_num =
      so3_log(sm.T_w_b.rotation().transpose() * sp.T_w_b.rotation()) / (2 * h);
  EXPECT_LT((v_num - s.v_w).norm(), 1e-7) << t;
  EXPECT_LT((a_num - s.a_w).norm(), 1e-6) << t;
  EXPECT_LT((w_num - s.omega_b).norm(), 1e-7) << t;
  EXPECT_LT((s.specific_force_b - s.T_w_b.rotation().transpose() * (s.a_w - gravity_w())).norm(),
            1e-12);
}

TEST(AnalyticMotion, DerivativesAreConsistent) {
  const AnalyticMotion m = make_handheld_motion();
  for (double t : {0.0, 0.37, 1.2, 2.9}) expect_consistent(m, t);
}

TEST(AnalyticMotion, StationaryStartRestsThenMovesSmoothly) {
  AnalyticMotion m = make_handheld_motion();
  m.stationary_start = true;
  m.stationary_until_s = 1.0;
  m.ramp_s = 0.8;
  const MotionState rest = m.at(0.5);
  EXPECT_LT(rest.v_w.norm(), 1e-15);
  EXPECT_LT(rest.omega_b.norm(), 1e-15);
  EXPECT_NEAR(rest.specific_force_b.norm(), kGravityMagnitude, 1e-12);
  EXPECT_GT(m.at(2.5).v_w.norm(), 0.3);
  for (double t : {1.0 + 1e-4, 1.3, 1.79, 1.81, 2.4}) expect_consistent(m, t);
}

}  // namespace
}  // namespace geoflow::test
