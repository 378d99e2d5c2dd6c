#include "imu/stationary_detection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "imu/analytic_motion.h"

namespace geoflow {
namespace {

using test::seconds_to_ns;

const Eigen::Vector3d kGyroBias(0.02, -0.015, 0.01);
const Eigen::Vector3d kAccelBias(0.05, -0.04, 0.03);

test::AnalyticMotion resting_then_moving(double rest_s) {
  test::AnalyticMotion m = test::make_handheld_motion();
  m.stationary_start = true;
  m.stationary_until_s = rest_s;
  m.ramp_s = 0.8;
  return m;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(StationaryDetection, FindsTheRestAndEstimatesBiasAndAttitude) {
  const test::AnalyticMotion m = resting_then_moving(1.2);
  const test::NoisyImu imu = test::sample_noisy_imu(m, 0, seconds_to_ns(3.0), 5'000'000,
                                                    ImuNoise{}, kGyroBias, kAccelBias, 11);
  const StationaryEstimate e = detect_stationary_start(imu.samples);
  ASSERT_TRUE(e.stationary) << e.reason;
  // The rest ends at 1.2 s; motion is below the noise for a little while after.
  EXPECT_GE(e.t_end_ns, seconds_to_ns(1.0));
  EXPECT_LE(e.t_end_ns, seconds_to_ns(1.7));
  EXPECT_LT((e.gyro_bias - kGyroBias).norm(), 0.1 * kGyroBias.norm());
  // Gravity direction in the body and roll/pitch against the true resting attitude. The
  // accelerometer bias tilts the estimate by up to |b_a| / g ~ 0.4 deg.
  const Eigen::Matrix3d R_true = m.at(0.0).T_w_b.rotation();
  const Eigen::Vector3d g_b_true = R_true.transpose() * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT(angle_deg(e.gravity_b, g_b_true), 1.0);
  EXPECT_LT(angle_deg(e.R_w_b * e.gravity_b, Eigen::Vector3d(0, 0, -1)), 1e-9);
  // Same roll and pitch as the truth (the motion's Euler angles at rest); yaw is free.
  EXPECT_NEAR(e.pitch, m.pitch.value(0.0), 1.0 * M_PI / 180.0);
  EXPECT_NEAR(e.roll, m.roll.value(0.0), 1.0 * M_PI / 180.0);
  const Eigen::Matrix3d yaw_only = R_true * e.R_w_b.transpose();
  EXPECT_LT((yaw_only * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.02);
  EXPECT_NEAR(e.accel_norm_mean, kGravityMagnitude, 0.1);
}

TEST(StationaryDetection, RejectsMotionAndShortRests) {
  const test::AnalyticMotion moving = test::make_handheld_motion();
  const test::NoisyImu imu = test::sample_noisy_imu(moving, 0, seconds_to_ns(2.0), 5'000'000,
                                                    ImuNoise{}, kGyroBias, kAccelBias, 12);
  const StationaryEstimate e = detect_stationary_start(imu.samples);
  EXPECT_FALSE(e.stationary);
  EXPECT_FALSE(e.reason.empty());

  const test::AnalyticMotion short_rest = resting_then_moving(0.2);
  const test::NoisyImu imu2 = test::sample_noisy_imu(short_rest, 0, seconds_to_ns(2.0),
                                                     5'000'000, ImuNoise{}, kGyroBias, kAccelBias, 13);
  EXPECT_FALSE(detect_stationary_start(imu2.samples).stationary);

  // A window shorter than the minimum duration is not a rest, even when still.
  ImuSamples still;
  for (int k = 0; k < 50; ++k) {
    still.push_back({k * 5'000'000LL, kGyroBias, Eigen::Vector3d(0, 0, kGravityMagnitude)});
  }
  const StationaryEstimate e3 = check_stationary(still);
  EXPECT_FALSE(e3.stationary);
  StationaryDetectionOptions o;
  o.min_duration_s = 0.2;
  EXPECT_TRUE(check_stationary(still, o).stationary);
  // A resting IMU whose accelerometer does not read gravity (wrong units) is not accepted.
  for (ImuSample& s : still) s.accel *= 1.0 / kGravityMagnitude;
  EXPECT_FALSE(check_stationary(still, o).stationary);
  std::swap(still[3], still[4]);
  EXPECT_THROW(detect_stationary_start(still, o), Error);
}

}  // namespace
}  // namespace geoflow
