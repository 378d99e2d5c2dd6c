#include "imu/imu_propagation.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/analytic_motion.h"

namespace geoflow {
namespace {

using test::seconds_to_ns;

const ImuBias kBias{Eigen::Vector3d(0.01, -0.02, 0.005), Eigen::Vector3d(-0.1, 0.05, 0.2)};

TEST(ImuPropagation, FollowsTheAnalyticTrajectory) {
  const test::AnalyticMotion motion = test::make_handheld_motion();
  const ImuSamples samples =
      test::sample_imu(motion, 0, seconds_to_ns(2.0), 1'000'000, kBias.b_g, kBias.b_a);
  const double t0 = 0.2503, t1 = 0.7511;  // frame times between samples
  const test::MotionState s0 = motion.at(t0), s1 = motion.at(t1);
  const NavState start{s0.T_w_b, s0.v_w};
  const NavState end = propagate_imu(start, seconds_to_ns(t0), kBias, samples, seconds_to_ns(t1),
                                     test::gravity_w());
  EXPECT_LT(so3_log(end.T_w_b.rotation().transpose() * s1.T_w_b.rotation()).norm(), 2e-6);
  EXPECT_LT((end.v_w - s1.v_w).norm(), 2e-6);
  EXPECT_LT((end.T_w_b.translation() - s1.T_w_b.translation()).norm(), 2e-6);

  // Every intermediate state follows the trajectory as well.
  const std::vector<StampedNavState> states = propagate_imu_states(
      start, seconds_to_ns(t0), kBias, samples, seconds_to_ns(t1), test::gravity_w());
  ASSERT_EQ(states.size(), 503u);  // start, the 501 samples 251..751 ms, end
  EXPECT_EQ(states.front().t_ns, seconds_to_ns(t0));
  EXPECT_EQ(states.back().t_ns, seconds_to_ns(t1));
  for (const StampedNavState& s : states) {
    const test::MotionState truth = motion.at(test::ns_to_seconds(s.t_ns));
    EXPECT_LT((s.state.T_w_b.translation() - truth.T_w_b.translation()).norm(), 2e-6);
  }
}

TEST(ImuPropagation, EqualsPreintegrationPredict) {
  const test::AnalyticMotion motion = test::make_handheld_motion();
  const ImuSamples samples =
      test::sample_imu(motion, 0, seconds_to_ns(2.0), 5'000'000, kBias.b_g, kBias.b_a);
  const int64_t t0 = 300'123'456, t1 = 1'234'567'890;
  const test::MotionState s0 = motion.at(test::ns_to_seconds(t0));
  const NavState start{s0.T_w_b, s0.v_w};
  const NavState prop = propagate_imu(start, t0, kBias, samples, t1, test::gravity_w());
  PreintegratedImu pre(kBias, ImuNoise{});
  pre.add_samples(samples, t0, t1);
  const NavState pred = pre.predict(start.T_w_b, start.v_w, kBias, test::gravity_w());
  EXPECT_LT(so3_log(prop.T_w_b.rotation().transpose() * pred.T_w_b.rotation()).norm(), 1e-12);
  EXPECT_LT((prop.v_w - pred.v_w).norm(), 1e-11);
  EXPECT_LT((prop.T_w_b.translation() - pred.T_w_b.translation()).norm(), 1e-11);
}

TEST(ImuPropagation, ConsecutiveCallsTile) {
  const test::AnalyticMotion motion = test::make_handheld_motion();
  const ImuSamples samples = test::sample_imu(motion, 0, seconds_to_ns(2.0), 5'000'000);
  const test::MotionState s0 = motion.at(0.1);
  const NavState start{s0.T_w_b, s0.v_w};
  const int64_t t0 = seconds_to_ns(0.1), t1 = 533'333'333, t2 = seconds_to_ns(0.9);
  const NavState mid = propagate_imu(start, t0, ImuBias{}, samples, t1, test::gravity_w());
  const NavState two = propagate_imu(mid, t1, ImuBias{}, samples, t2, test::gravity_w());
  const NavState one = propagate_imu(start, t0, ImuBias{}, samples, t2, test::gravity_w());
  EXPECT_LT((two.T_w_b.translation() - one.T_w_b.translation()).norm(), 1e-6);
  EXPECT_LT((two.v_w - one.v_w).norm(), 1e-6);
}

TEST(ImuPropagation, RestStaysAtRestAndErrorsAreReported) {
  ImuSamples samples;
  for (int k = 0; k <= 100; ++k) {
    samples.push_back({k * 5'000'000LL, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)});
  }
  const NavState start{SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 3)),
                       Eigen::Vector3d::Zero()};
  const NavState end =
      propagate_imu(start, 0, ImuBias{}, samples, 500'000'000, test::gravity_w());
  EXPECT_LT((end.T_w_b.translation() - start.T_w_b.translation()).norm(), 1e-12);
  EXPECT_LT(end.v_w.norm(), 1e-12);
  const NavState same = propagate_imu(start, 100, ImuBias{}, samples, 100, test::gravity_w());
  EXPECT_EQ(same.T_w_b.translation(), start.T_w_b.translation());
  EXPECT_THROW(propagate_imu(start, 200, ImuBias{}, samples, 100, test::gravity_w()), Error);
  EXPECT_THROW(propagate_imu(start, 0, ImuBias{}, samples, 600'000'000, test::gravity_w()),
               Error);
  EXPECT_THROW(propagate_imu_step(start, -1.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                  ImuBias{}, test::gravity_w()),
               Error);
}

}  // namespace
}  // namespace geoflow
