#include "imu/preintegration.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/analytic_motion.h"
#include "imu/imu_residual.h"

namespace geoflow {
namespace {

using test::AnalyticMotion;
using test::make_handheld_motion;
using test::ns_to_seconds;
using test::sample_imu;
using test::seconds_to_ns;

struct DeltaErrors {
  double R, v, p;
};

DeltaErrors delta_errors(const PreintegratedImu& pre, const test::TrueDeltas& truth) {
  return {so3_log(pre.delta_R().transpose() * truth.dR).norm(), (pre.delta_v() - truth.dv).norm(),
          (pre.delta_p() - truth.dp).norm()};
}

// Noise-free pre-integration of [t0, t0 + 0.5 s] at `rate_hz` of the handheld motion.
DeltaErrors noise_free_errors(double rate_hz) {
  const AnalyticMotion motion = make_handheld_motion();
  const int64_t t0 = seconds_to_ns(0.3), t1 = seconds_to_ns(0.8);
  const int64_t period = seconds_to_ns(1.0 / rate_hz);
  const ImuSamples samples = sample_imu(motion, t0, t1, period);
  PreintegratedImu pre(ImuBias{}, ImuNoise{});
  pre.add_samples(samples, t0, t1);
  EXPECT_NEAR(pre.dt(), 0.5, 1e-12);
  return delta_errors(pre, test::true_deltas(motion, ns_to_seconds(t0), ns_to_seconds(t1)));
}

// Exact samples at 2 kHz: the midpoint scheme is second order in the period; measured errors
// 3.7e-8 rad, 2.2e-7 m/s, 7.7e-8 m (8.7e-7 m/s at 1 kHz, 2.2e-5 m/s at 200 Hz).
TEST(Preintegration, NoiseFreeMatchesGroundTruthAt2kHz) {
  const DeltaErrors e = noise_free_errors(2000.0);
  EXPECT_LT(e.R, 1e-6);
  EXPECT_LT(e.v, 1e-6);
  EXPECT_LT(e.p, 1e-6);
}

TEST(Preintegration, ErrorIsSecondOrderInSamplePeriod) {
  const DeltaErrors e200 = noise_free_errors(200.0), e400 = noise_free_errors(400.0);
  // Halving the period divides the error by ~4 for a second-order scheme (2 for first order).
  EXPECT_GT(e200.R / e400.R, 3.5);
  EXPECT_LT(e200.R / e400.R, 4.5);
  EXPECT_GT(e200.v / e400.v, 3.5);
  EXPECT_LT(e200.v / e400.v, 4.5);
  EXPECT_GT(e200.p / e400.p, 3.5);
  EXPECT_LT(e200.p / e400.p, 4.5);
  // And already small at a typical 200 Hz.
  EXPECT_LT(e200.R, 2e-5);
  EXPECT_LT(e200.v, 1e-4);
  EXPECT_LT(e200.p, 1e-4);
}

// A bias in the samples equal to the linearisation bias is removed exactly.
TEST(Preintegration, LinearisationBiasIsRemoved) {
  const AnalyticMotion motion = make_handheld_motion();
  const int64_t t0 = seconds_to_ns(0.3), t1 = seconds_to_ns(0.8), period = 500'000;
  const ImuBias bias{Eigen::Vector3d(0.02, -0.01, 0.03), Eigen::Vector3d(0.2, 0.1, -0.15)};
  PreintegratedImu pre(bias, ImuNoise{});
  pre.add_samples(sample_imu(motion, t0, t1, period, bias.b_g, bias.b_a), t0, t1);
  const DeltaErrors e =
      delta_errors(pre, test::true_deltas(motion, ns_to_seconds(t0), ns_to_seconds(t1)));
  EXPECT_LT(e.R, 1e-6);
  EXPECT_LT(e.v, 1e-6);
  EXPECT_LT(e.p, 1e-6);
}

PreintegratedImu make_preintegration(const ImuBias& lin_bias, int64_t period = 5'000'000) {
  const AnalyticMotion motion = make_handheld_motion();
  const int64_t t0 = seconds_to_ns(0.3), t1 = seconds_to_ns(0.8);
  PreintegratedImu pre(lin_bias, ImuNoise{});
  pre.add_samples(sample_imu(motion, t0, t1, period, Eigen::Vector3d(0.01, 0.02, -0.01),
                             Eigen::Vector3d(0.1, -0.2, 0.05)),
                  t0, t1);
  return pre;
}

TEST(Preintegration, BiasJacobiansMatchNumericDifferentiation) {
  const ImuBias b0{Eigen::Vector3d(0.015, 0.01, -0.02), Eigen::Vector3d(0.05, -0.1, 0.1)};
  const PreintegratedImu pre = make_preintegration(b0);
  const double h = 1e-5;
  Eigen::Matrix3d dR_g, dv_g, dv_a, dp_g, dp_a;
  for (int k = 0; k < 3; ++k) {
    for (int sensor = 0; sensor < 2; ++sensor) {
      ImuBias plus = b0, minus = b0;
      (sensor == 0 ? plus.b_g : plus.b_a)(k) += h;
      (sensor == 0 ? minus.b_g : minus.b_a)(k) -= h;
      PreintegratedImu p = pre, m = pre;
      p.reintegrate(plus);
      m.reintegrate(minus);
      const Eigen::Vector3d dR =
          (so3_log(pre.delta_R().transpose() * p.delta_R()) -
           so3_log(pre.delta_R().transpose() * m.delta_R())) / (2 * h);
      const Eigen::Vector3d dv = (p.delta_v() - m.delta_v()) / (2 * h);
      const Eigen::Vector3d dp = (p.delta_p() - m.delta_p()) / (2 * h);
      if (sensor == 0) {
        dR_g.col(k) = dR, dv_g.col(k) = dv, dp_g.col(k) = dp;
      } else {
        EXPECT_LT(dR.norm(), 1e-9);  // the accelerometer bias does not touch rotation
        dv_a.col(k) = dv, dp_a.col(k) = dp;
      }
    }
  }
  EXPECT_LT((pre.dR_dbg() - dR_g).norm(), 1e-8 * pre.dR_dbg().norm());
  EXPECT_LT((pre.dv_dbg() - dv_g).norm(), 1e-7 * pre.dv_dbg().norm());
  EXPECT_LT((pre.dp_dbg() - dp_g).norm(), 1e-7 * pre.dp_dbg().norm());
  EXPECT_LT((pre.dv_dba() - dv_a).norm(), 1e-8 * pre.dv_dba().norm());
  EXPECT_LT((pre.dp_dba() - dp_a).norm(), 1e-8 * pre.dp_dba().norm());
  // Sanity: over 0.5 s, dv/dba ~ -0.5 s * I-ish and dR/dbg ~ -0.5 s * I-ish in magnitude.
  EXPECT_NEAR(pre.dv_dba().norm(), 0.5 * std::sqrt(3.0), 0.05);
}

TEST(Preintegration, FirstOrderCorrectionApproximatesReintegration) {
  const ImuBias b0;
  const PreintegratedImu pre = make_preintegration(b0);
  ImuBias b1;
  b1.b_g = Eigen::Vector3d(0.006, -0.004, 0.005);
  b1.b_a = Eigen::Vector3d(0.05, 0.08, -0.06);
  PreintegratedImu re = pre;
  re.reintegrate(b1);
  const double err_R = so3_log(pre.corrected_delta_R(b1).transpose() * re.delta_R()).norm();
  const double err_v = (pre.corrected_delta_v(b1) - re.delta_v()).norm();
  const double err_p = (pre.corrected_delta_p(b1) - re.delta_p()).norm();
  // Zeroth order (no correction) for comparison.
  const double raw_R = so3_log(pre.delta_R().transpose() * re.delta_R()).norm();
  const double raw_v = (pre.delta_v() - re.delta_v()).norm();
  const double raw_p = (pre.delta_p() - re.delta_p()).norm();
  EXPECT_LT(err_R, 1e-3 * raw_R);
  EXPECT_LT(err_v, 2e-2 * raw_v);
  EXPECT_LT(err_p, 2e-2 * raw_p);
  EXPECT_LT(err_R, 1e-6);
  EXPECT_LT(err_v, 2e-4);
  EXPECT_LT(err_p, 5e-5);

  // A pure accelerometer-bias change is linear in dv and dp: the correction is exact.
  ImuBias b2 = b0;
  b2.b_a = Eigen::Vector3d(0.3, -0.2, 0.4);
  PreintegratedImu re2 = pre;
  re2.reintegrate(b2);
  EXPECT_LT((pre.corrected_delta_v(b2) - re2.delta_v()).norm(), 1e-12);
  EXPECT_LT((pre.corrected_delta_p(b2) - re2.delta_p()).norm(), 1e-12);
  EXPECT_LT(so3_log(pre.corrected_delta_R(b2).transpose() * re2.delta_R()).norm(), 1e-12);
}

TEST(Preintegration, NeedsReintegrationThresholds) {
  const PreintegratedImu pre(ImuBias{}, ImuNoise{});
  ImuBias b;
  EXPECT_FALSE(pre.needs_reintegration(b));
  b.b_g = Eigen::Vector3d(0.009, 0, 0);
  EXPECT_FALSE(pre.needs_reintegration(b));
  b.b_g = Eigen::Vector3d(0.011, 0, 0);
  EXPECT_TRUE(pre.needs_reintegration(b));
  EXPECT_FALSE(pre.needs_reintegration(b, 0.02, 0.1));
  b.b_a = Eigen::Vector3d(0, 0.2, 0);
  EXPECT_TRUE(pre.needs_reintegration(b, 0.02, 0.1));
}

TEST(Preintegration, ReintegrateEqualsFreshIntegration) {
  const ImuBias b1{Eigen::Vector3d(0.01, 0.0, -0.02), Eigen::Vector3d(0.1, 0.2, 0.3)};
  PreintegratedImu re = make_preintegration(ImuBias{});
  re.reintegrate(b1);
  const PreintegratedImu fresh = make_preintegration(b1);
  EXPECT_LT((re.delta_R() - fresh.delta_R()).norm(), 1e-14);
  EXPECT_LT((re.delta_v() - fresh.delta_v()).norm(), 1e-13);
  EXPECT_LT((re.delta_p() - fresh.delta_p()).norm(), 1e-13);
  EXPECT_LT((re.covariance() - fresh.covariance()).norm(), 1e-14 * fresh.covariance().norm());
  EXPECT_LT((re.dp_dbg() - fresh.dp_dbg()).norm(), 1e-13);
  EXPECT_EQ(re.linearization_bias().b_a, b1.b_a);
}

void expect_same(const PreintegratedImu& a, const PreintegratedImu& b, double tol,
                 double relative_covariance_tol) {
  EXPECT_NEAR(a.dt(), b.dt(), 1e-12);
  EXPECT_LT(so3_log(a.delta_R().transpose() * b.delta_R()).norm(), tol);
  EXPECT_LT((a.delta_v() - b.delta_v()).norm(), tol);
  EXPECT_LT((a.delta_p() - b.delta_p()).norm(), tol);
  EXPECT_LT((a.dR_dbg() - b.dR_dbg()).norm(), tol);
  EXPECT_LT((a.dv_dbg() - b.dv_dbg()).norm(), tol);
  EXPECT_LT((a.dv_dba() - b.dv_dba()).norm(), tol);
  EXPECT_LT((a.dp_dbg() - b.dp_dbg()).norm(), tol);
  EXPECT_LT((a.dp_dba() - b.dp_dba()).norm(), tol);
  EXPECT_LT((a.covariance() - b.covariance()).norm(),
            relative_covariance_tol * b.covariance().norm());
}

TEST(Preintegration, TilingAndMergeEqualTheSingleInterval) {
  const AnalyticMotion motion = make_handheld_motion();
  const int64_t period = 5'000'000;
  const ImuSamples samples = sample_imu(motion, 0, seconds_to_ns(2.0), period);
  const ImuBias bias{Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0.1, 0)};
  const int64_t t0 = 301'234'567, t2 = 1'105'000'001;
  for (int64_t t1 : {int64_t{700'000'000} /* on a sample */, int64_t{701'234'567} /* between */}) {
    PreintegratedImu single(bias, ImuNoise{});
    single.add_samples(samples, t0, t2);
    PreintegratedImu first(bias, ImuNoise{}), second(ImuBias{}, ImuNoise{});
    first.add_samples(samples, t0, t1);
    second.add_samples(samples, t1, t2);
    PreintegratedImu incremental(bias, ImuNoise{});
    incremental.add_samples(samples, t0, t1);
    incremental.add_samples(samples, t1, t2);
    PreintegratedImu merged = first;
    merged.merge(second);  // second's steps re-integrated at first's bias
    SCOPED_TRACE(t1);
    expect_same(merged, incremental, 1e-13, 1e-13);
    ASSERT_TRUE(merged.t_start_ns() && merged.t_end_ns());
    EXPECT_EQ(*merged.t_start_ns(), t0);
    EXPECT_EQ(*merged.t_end_ns(), t2);
    // Splitting on a sample gives exactly the single interval's steps; between samples the one
    // step that is split into two differs at second order only (the covariance of a split step
    // differs in its dt^3 terms).
    const bool on_sample = t1 % period == 0;
    expect_same(merged, single, on_sample ? 1e-13 : 1e-6, on_sample ? 1e-13 : 1e-4);
  }
}

TEST(Preintegration, RejectsNonContiguousIntervals) {
  const ImuSamples samples = sample_imu(make_handheld_motion(), 0, seconds_to_ns(1.0), 5'000'000);
  PreintegratedImu a(ImuBias{}, ImuNoise{}), b(ImuBias{}, ImuNoise{});
  a.add_samples(samples, 0, 300'000'000);
  EXPECT_THROW(a.add_samples(samples, 310'000'000, 400'000'000), Error);
  b.add_samples(samples, 310'000'000, 400'000'000);
  EXPECT_THROW(a.merge(b), Error);
  EXPECT_THROW(a.add_samples(samples, 300'000'000, 300'000'000), Error);
  EXPECT_THROW(a.add_samples(samples, 300'000'000, 2'000'000'000), Error);  // past the samples
  EXPECT_THROW(a.integrate(0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), Error);
  EXPECT_THROW(a.integrate(0.005, Eigen::Vector3d::Constant(NAN), Eigen::Vector3d::Zero()), Error);
  const PreintegratedImu empty(ImuBias{}, ImuNoise{});
  EXPECT_THROW(empty.information(), Error);
}

// At rest with identity attitude change the rotation and bias blocks have closed forms.
TEST(Preintegration, CovarianceKnownAnswerAtRest) {
  const ImuNoise noise;
  PreintegratedImu pre(ImuBias{}, noise);
  const double dt = 0.005;
  const int n = 100;
  for (int k = 0; k < n; ++k) pre.integrate(dt, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81));
  const double T = n * dt;
  const Matrix15d P = pre.covariance();
  const double sg = noise.gyroscope_noise_density, sa = noise.accelerometer_noise_density;
  const double rg = noise.gyroscope_random_walk, ra = noise.accelerometer_random_walk;
  // Rotation: sum of white noise plus the drift of the gyro bias inside the interval:
  // Var = sg^2 T + rg^2 * sum_k (k dt)^2 dt ~= sg^2 T + rg^2 T^3 / 3.
  double drift_sum = 0.0;
  for (int k = 0; k < n; ++k) drift_sum += (k * dt) * (k * dt) * dt;
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(P(a, a), sg * sg * T + rg * rg * drift_sum, 1e-6 * P(a, a));
    EXPECT_NEAR(P(9 + a, 9 + a), rg * rg * T, 1e-12 * rg * rg * T);
    EXPECT_NEAR(P(12 + a, 12 + a), ra * ra * T, 1e-12 * ra * ra * T);
  }
  // Velocity along gravity (z) sees accelerometer noise only: sa^2 T + ra^2 sum (k dt)^2 dt.
  EXPECT_NEAR(P(5, 5), sa * sa * T + ra * ra * drift_sum, 1e-6 * P(5, 5));
  // Horizontal velocity also sees the rotation error tilting gravity: + g^2 sg^2 T^3 / 3.
  const double tilt = 9.81 * 9.81 * sg * sg * T * T * T / 3.0;
  EXPECT_NEAR(P(3, 3), P(5, 5) + tilt, 0.03 * tilt);
  EXPECT_NEAR(P(4, 4), P(5, 5) + tilt, 0.03 * tilt);
  // Information is the inverse; the square root squares to it.
  const Matrix15d info = pre.information();
  EXPECT_LT((info * P - Matrix15d::Identity()).norm(), 1e-6);
  const Matrix15d S = pre.sqrt_information();
  EXPECT_LT((S.transpose() * S - info).norm(), 1e-9 * info.norm());
}

// Zero random-walk densities leave the bias block of the covariance zero: the information
// stays finite (floored eigenvalues) and is still the inverse on the rest.
TEST(Preintegration, InformationIsFiniteForRankDeficientCovariance) {
  ImuNoise noise;
  noise.gyroscope_random_walk = 0.0;
  noise.accelerometer_random_walk = 0.0;
  PreintegratedImu pre(ImuBias{}, noise);
  for (int k = 0; k < 40; ++k) {
    pre.integrate(0.005, Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(0.5, 0.2, 9.7));
  }
  const Matrix15d P = pre.covariance();
  EXPECT_EQ((P.bottomRightCorner<6, 6>().norm()), 0.0);
  const Matrix15d info = pre.information();
  ASSERT_TRUE(info.allFinite());
  const Eigen::Matrix<double, 9, 9> P9 = P.topLeftCorner<9, 9>();
  EXPECT_LT((info.topLeftCorner<9, 9>() * P9 - Eigen::Matrix<double, 9, 9>::Identity()).norm(),
            1e-6);
  EXPECT_TRUE(pre.sqrt_information().allFinite());
}

// Seeded noisy runs: the residual at the true states is distributed with the propagated
// covariance (normalised estimation error squared ~ chi-square).
TEST(Preintegration, CovarianceIsConsistentWithNoisySamples) {
  const AnalyticMotion motion = make_handheld_motion();
  const ImuNoise noise;  // ADIS16448 densities
  const int64_t t0 = seconds_to_ns(0.3), t1 = seconds_to_ns(0.8), period = 5'000'000;
  const Eigen::Vector3d b_g0(0.01, -0.02, 0.015), b_a0(0.1, 0.05, -0.08);
  const test::MotionState si = motion.at(ns_to_seconds(t0)), sj = motion.at(ns_to_seconds(t1));
  const int runs = 500;
  double nees9 = 0.0, nees15 = 0.0;
  for (int run = 0; run < runs; ++run) {
    const test::NoisyImu imu =
        test::sample_noisy_imu(motion, t0, t1, period, noise, b_g0, b_a0, 1000 + run);
    PreintegratedImu pre(ImuBias{b_g0, b_a0}, noise);
    pre.add_samples(imu.samples, t0, t1);
    const ImuState state_i{si.T_w_b, si.v_w, ImuBias{imu.b_g.front(), imu.b_a.front()}};
    const ImuState state_j{sj.T_w_b, sj.v_w, ImuBias{imu.b_g.back(), imu.b_a.back()}};
    const ImuResidual r = imu_residual(pre, state_i, state_j, test::gravity_w());
    const Matrix15d P = pre.covariance();
    nees9 += r.head<9>().dot(P.topLeftCorner<9, 9>().ldlt().solve(r.head<9>()));
    nees15 += r.dot(pre.information() * r);
  }
  nees9 /= runs;
  nees15 /= runs;
  // The mean of 500 chi-square(k) draws has standard deviation sqrt(2k / 500): the bounds are
  // about 3 sigma (a 99.7% interval), plus room for the deterministic midpoint error.
  EXPECT_GT(nees9, 9.0 - 3.0 * std::sqrt(18.0 / runs));
  EXPECT_LT(nees9, 9.0 + 3.0 * std::sqrt(18.0 / runs));
  EXPECT_GT(nees15, 15.0 - 3.0 * std::sqrt(30.0 / runs));
  EXPECT_LT(nees15, 15.0 + 3.0 * std::sqrt(30.0 / runs));
  RecordProperty("nees9", std::to_string(nees9));
  RecordProperty("nees15", std::to_string(nees15));
  std::printf("NEES over %d runs: 9-dim %.3f (expect 9), 15-dim %.3f (expect 15)\n", runs, nees9,
              nees15);
}

TEST(Preintegration, PredictFollowsTheTrajectory) {
  const AnalyticMotion motion = make_handheld_motion();
  const int64_t t0 = seconds_to_ns(0.3), t1 = seconds_to_ns(0.8);
  const ImuBias bias{Eigen::Vector3d(0.01, 0.02, -0.01), Eigen::Vector3d(0.1, -0.2, 0.05)};
  PreintegratedImu pre(ImuBias{}, ImuNoise{});
  pre.add_samples(sample_imu(motion, t0, t1, 500'000, bias.b_g, bias.b_a), t0, t1);
  pre.reintegrate(bias);
  const test::MotionState si = motion.at(0.3), sj = motion.at(0.8);
  const NavState pred = pre.predict(si.T_w_b, si.v_w, bias, test::gravity_w());
  EXPECT_LT(so3_log(pred.T_w_b.rotation().transpose() * sj.T_w_b.rotation()).norm(), 1e-6);
  EXPECT_LT((pred.v_w - sj.v_w).norm(), 1e-6);
  EXPECT_LT((pred.T_w_b.translation() - sj.T_w_b.translation()).norm(), 1e-6);
}

}  // namespace
}  // namespace geoflow
