#include "imu/imu_interpolation.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace geoflow {
namespace {

ImuSamples ramp_samples() {
  ImuSamples s;
  for (int k = 0; k < 5; ++k) {
    const double x = k;
    s.push_back({k * 10'000'000LL, Eigen::Vector3d(x, 2 * x, -x), Eigen::Vector3d(1, x * x, 0)});
  }
  return s;
}

TEST(ImuInterpolation, LinearBetweenSamplesExactOnSamples) {
  const ImuSamples s = ramp_samples();
  const ImuSample mid = interpolate_imu(s, 15'000'000);
  EXPECT_EQ(mid.t_ns, 15'000'000);
  EXPECT_LT((mid.gyro - Eigen::Vector3d(1.5, 3.0, -1.5)).norm(), 1e-15);
  EXPECT_LT((mid.accel - Eigen::Vector3d(1, 2.5, 0)).norm(), 1e-15);  // linear, not x^2
  const ImuSample on = interpolate_imu(s, 20'000'000);
  EXPECT_EQ(on.accel, s[2].accel);
}

TEST(ImuInterpolation, MeasurementsBetweenKeepInteriorSamples) {
  const ImuSamples s = ramp_samples();
  const ImuSamples m = imu_measurements_between(s, 5'000'000, 30'000'000);
  ASSERT_EQ(m.size(), 4u);  // 5 ms (interp), 10, 20 (samples), 30 ms (on a sample)
  EXPECT_EQ(m[0].t_ns, 5'000'000);
  EXPECT_EQ(m[1].t_ns, 10'000'000);
  EXPECT_EQ(m[2].t_ns, 20'000'000);
  EXPECT_EQ(m[3].t_ns, 30'000'000);
  EXPECT_LT((m[0].gyro - Eigen::Vector3d(0.5, 1.0, -0.5)).norm(), 1e-15);
  // An interval starting exactly on a sample does not repeat it.
  const ImuSamples m2 = imu_measurements_between(s, 10'000'000, 20'000'000);
  ASSERT_EQ(m2.size(), 2u);
}

TEST(ImuInterpolation, ExtrapolationLimitAndBadInput) {
  const ImuSamples s = ramp_samples();
  const ImuSample held = interpolate_imu(s, 45'000'000, 10'000'000);
  EXPECT_EQ(held.gyro, s.back().gyro);
  EXPECT_EQ(held.t_ns, 45'000'000);
  EXPECT_THROW(interpolate_imu(s, 61'000'000, 20'000'000), Error);
  EXPECT_THROW(interpolate_imu(s, -21'000'000, 20'000'000), Error);
  EXPECT_THROW(interpolate_imu(ImuSamples{}, 0), Error);
  ImuSamples unsorted = s;
  std::swap(unsorted[1], unsorted[2]);
  EXPECT_THROW(interpolate_imu(unsorted, 15'000'000), Error);
  EXPECT_THROW(imu_measurements_between(s, 20'000'000, 20'000'000), Error);
}

}  // namespace
}  // namespace geoflow
