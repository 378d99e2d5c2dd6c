#include "sim/imu_simulator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

constexpr int64_t kSecond = 1000000000;
const Eigen::Vector3d kGravity(0.0, 0.0, -kGravityMagnitude);

struct NavState {
  Eigen::Quaterniond q;
  Eigen::Vector3d v, p;
};

// Time derivative of (q, v, p) for one measurement: q' = q (0, w) / 2, v' = R f + g, p' = v.
struct NavRate {
  Eigen::Vector4d dq;  // coefficients (x, y, z, w)
  Eigen::Vector3d dv, dp;
};

NavRate nav_rate(const Eigen::Vector4d& qc, const Eigen::Vector3d& v, const ImuSample& m) {
  const Eigen::Quaterniond q(qc(3), qc(0), qc(1), qc(2));
  const Eigen::Quaterniond dq = q * Eigen::Quaterniond(0.0, m.gyro.x(), m.gyro.y(), m.gyro.z());
  NavRate r;
  r.dq = 0.5 * dq.coeffs();
  r.dv = q.normalized() * m.accel + kGravity;
  r.dp = v;
  return r;
}

// Classic RK4 over two sample intervals: the middle sample is the half-step measurement.
NavState integrate_rk4(const NavState& start, const ImuSamples& samples, std::size_t first,
                       std::size_t last) {
  NavState s = start;
  for (std::size_t k = first; k + 2 <= last; k += 2) {
    const double h = 1e-9 * static_cast<double>(samples[k + 2].t_ns - samples[k].t_ns);
    const Eigen::Vector4d q0 = s.q.coeffs();
    const NavRate k1 = nav_rate(q0, s.v, samples[k]);
    const NavRate k2 = nav_rate(q0 + 0.5 * h * k1.dq, s.v + 0.5 * h * k1.dv, samples[k + 1]);
    const NavRate k3 = nav_rate(q0 + 0.5 * h * k2.dq, s.v + 0.5 * h * k2.dv, samples[k + 1]);
    const NavRate k4 = nav_rate(q0 + h * k3.dq, s.v + h * k3.dv, samples[k + 2]);
    const Eigen::Vector4d q1 = q0 + h / 6.0 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
    s.p += h / 6.0 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    s.v += h / 6.0 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    s.q = Eigen::Quaterniond(q1(3), q1(0), q1(1), q1(2)).normalized();
  }
  return s;
}

// First-order (rectangle) integration: simple enough that its noise response is the textbook
// one (rotation error variance sigma^2 T, position sigma^2 T^3 / 3).
NavState integrate_euler(const NavState& start, const ImuSamples& samples, std::size_t count) {
  NavState s = start;
  for (std::size_t k = 0; k + 1 < count; ++k) {
    const double dt = 1e-9 * static_cast<double>(samples[k + 1].t_ns - samples[k].t_ns);
    const Eigen::Vector3d a_w = s.q * samples[k].accel + kGravity;
    s.p += s.v * dt + 0.5 * a_w * dt * dt;
    s.v += a_w * dt;
    s.q = (s.q * so3_exp_quat(samples[k].gyro * dt)).normalized();
  }
  return s;
}

NavState true_state(const BodyState& b) { return {b.T_w_b.quaternion(), b.v_w, b.T_w_b.translation()}; }

TEST(ImuSimulatorTest, NoiseFreeSamplesAreExactAndTimed) {
  const auto traj = make_room_trajectory(MotionStyle::kHandheld, 2.0, 3, 1000 * kSecond);
  const SimulatedImu imu = simulate_imu(*traj, ImuNoise(), 200.0, false, 11);
  ASSERT_EQ(imu.samples.size(), 401u);
  ASSERT_EQ(imu.b_g.size(), 401u);
  ASSERT_EQ(imu.b_a.size(), 401u);
  for (std::size_t k = 0; k < imu.samples.size(); ++k) {
    EXPECT_EQ(imu.samples[k].t_ns, 1000 * kSecond + static_cast<int64_t>(k) * 5000000);
    const ImuSample ideal = ideal_imu_sample(traj->at(imu.samples[k].t_ns));
    EXPECT_EQ(imu.samples[k].gyro, ideal.gyro);
    EXPECT_EQ(imu.samples[k].accel, ideal.accel);
    EXPECT_EQ(imu.b_g[k], Eigen::Vector3d::Zero());
    EXPECT_EQ(imu.b_a[k], Eigen::Vector3d::Zero());
  }
  // Static start: the accelerometer reads +g "up" in the body frame, the gyro zero.
  const BodyState s0 = traj->at(traj->start_ns());
  const ImuSample& m0 = imu.samples[0];
  EXPECT_EQ(m0.gyro, Eigen::Vector3d::Zero());
  EXPECT_NEAR(m0.accel.norm(), kGravityMagnitude, 1e-12);
  EXPECT_NEAR((s0.T_w_b.rotation() * m0.accel - Eigen::Vector3d(0, 0, kGravityMagnitude)).norm(),
              0.0, 1e-12);
  // A level static body reads exactly (0, 0, 9.81).
  BodyState level;
  EXPECT_NEAR((ideal_imu_sample(level).accel - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.0, 1e-15);
}

// THE IMU CHECK: integrating the noise-free IMU from the true initial state follows the
// ground-truth trajectory to < 1 mm over 2 s.
TEST(ImuSimulatorTest, NoiseFreeIntegrationFollowsGroundTruth) {
  struct Case {
    std::unique_ptr<SimTrajectory> trajectory;
    int64_t from;
  };
  std::vector<Case> cases;
  cases.push_back({make_room_trajectory(MotionStyle::kHandheld, 8.0, 1), 0});
  cases.push_back({make_room_trajectory(MotionStyle::kHandheld, 8.0, 2), 4 * kSecond});
  cases.push_back({make_room_trajectory(MotionStyle::kAggressive, 8.0, 3), 3 * kSecond});
  cases.push_back({make_corridor_loop_trajectory(MotionStyle::kHandheld, 60.0, 4), 20 * kSecond});
  cases.push_back({make_corridor_loop_trajectory(MotionStyle::kAggressive, 30.0, 5), 10 * kSecond});
  for (const Case& c : cases) {
    const SimulatedImu imu = simulate_imu(*c.trajectory, ImuNoise(), 200.0, false, 0);
    const std::size_t first = static_cast<std::size_t>(c.from / 5000000);
    const std::size_t last = first + 400;  // 2 s at 200 Hz
    ASSERT_LT(last, imu.samples.size());
    const NavState start = true_state(c.trajectory->at(imu.samples[first].t_ns));
    const BodyState truth = c.trajectory->at(imu.samples[last].t_ns);
    const NavState end = integrate_rk4(start, imu.samples, first, last);
    const double p_err = (end.p - truth.T_w_b.translation()).norm();
    const double v_err = (end.v - truth.v_w).norm();
    const double r_err = so3_log(Eigen::Matrix3d(end.q.toRotationMatrix().transpose() *
                                                 truth.T_w_b.rotation())).norm();
    // The requirement is < 1 mm; RK4 on the exact samples reaches ~1e-8 m, so a much tighter
    // bound catches small modelling errors (e.g. a sample timing or frame slip) as well.
    EXPECT_LT(p_err, 1e-6);
    EXPECT_LT(v_err, 1e-6);
    EXPECT_LT(r_err, 1e-8);
    // The body really moved (this is not a trivially static check).
    EXPECT_GT((truth.T_w_b.translation() - start.p).norm(), 0.05);
  }
}

// The handheld start (static, then blended into motion) has no jumps in the IMU signals:
// consecutive noise-free samples differ by at most jerk * dt.
TEST(ImuSimulatorTest, HandheldStartHasNoImuJumps) {
  for (uint64_t seed : {0ull, 1ull, 2ull}) {
    for (int corridor = 0; corridor < 2; ++corridor) {
      const auto traj = corridor ? make_corridor_loop_trajectory(MotionStyle::kHandheld, 60.0, seed)
                                 : make_room_trajectory(MotionStyle::kHandheld, 6.0, seed);
      const SimulatedImu imu = simulate_imu(*traj, ImuNoise(), 200.0, false, 0);
      double max_accel_step = 0.0, max_gyro_step = 0.0;
      for (std::size_t k = 1; k < 1200 && k < imu.samples.size(); ++k) {
        max_accel_step = std::max(max_accel_step,
                                  (imu.samples[k].accel - imu.samples[k - 1].accel).norm());
        max_gyro_step = std::max(max_gyro_step,
                                 (imu.samples[k].gyro - imu.samples[k - 1].gyro).norm());
      }
      EXPECT_LT(max_accel_step, 0.2);   // < 40 m/s^3 of jerk at 200 Hz (walking bob: <= 30)
      EXPECT_LT(max_gyro_step, 0.02);   // < 4 rad/s^2
      // Static part: exactly constant readings.
      for (std::size_t k = 1; k <= 200; ++k) {
        EXPECT_EQ(imu.samples[k].accel, imu.samples[0].accel);
        EXPECT_EQ(imu.samples[k].gyro, Eigen::Vector3d::Zero());
      }
      EXPECT_NE(imu.samples[260].accel, imu.samples[0].accel);
    }
  }
}

// Runs `seeds` noisy simulations and returns per-axis errors against the noise-free run, both
// integrated with the same first-order scheme over the whole trajectory.
struct ErrorSpread {
  double rotation_variance = 0.0, position_variance = 0.0, gyro_bias_variance = 0.0;
  double gyro_white_sigma = 0.0, accel_white_sigma = 0.0;
};

ErrorSpread spread(const SimTrajectory& traj, const ImuNoise& noise, int seeds) {
  const SimulatedImu clean = simulate_imu(traj, noise, 200.0, false, 0);
  const NavState start = true_state(traj.at(traj.start_ns()));
  const NavState ref = integrate_euler(start, clean.samples, clean.samples.size());
  ErrorSpread out;
  double gyro_sq = 0.0, accel_sq = 0.0;
  long n_white = 0;
  for (int s = 0; s < seeds; ++s) {
    ImuSimOptions options;
    options.random_initial_bias = false;
    options.seed = 1000 + s;
    const SimulatedImu noisy = simulate_imu(traj, noise, options);
    const NavState est = integrate_euler(start, noisy.samples, noisy.samples.size());
    const Eigen::Vector3d dr = so3_log(Eigen::Matrix3d(ref.q.toRotationMatrix().transpose() *
                                                       est.q.toRotationMatrix()));
    const Eigen::Vector3d dp = est.p - ref.p;
    const Eigen::Vector3d db = noisy.b_g.back() - noisy.b_g.front();
    out.rotation_variance += dr.squaredNorm() / 3.0;
    out.position_variance += dp.squaredNorm() / 3.0;
    out.gyro_bias_variance += db.squaredNorm() / 3.0;
    for (std::size_t k = 0; k < noisy.samples.size(); k += 7) {
      gyro_sq += (noisy.samples[k].gyro - clean.samples[k].gyro - noisy.b_g[k]).squaredNorm() / 3;
      accel_sq += (noisy.samples[k].accel - clean.samples[k].accel - noisy.b_a[k]).squaredNorm() / 3;
      ++n_white;
    }
  }
  out.rotation_variance /= seeds;
  out.position_variance /= seeds;
  out.gyro_bias_variance /= seeds;
  out.gyro_white_sigma = std::sqrt(gyro_sq / n_white);
  out.accel_white_sigma = std::sqrt(accel_sq / n_white);
  return out;
}

void expect_ratio(double measured, double predicted, const char* what) {
  ASSERT_GT(predicted, 0.0);
  const double ratio = measured / predicted;
  EXPECT_GT(ratio, 1.0 / 1.3) << what << ": measured " << measured << " predicted " << predicted;
  EXPECT_LT(ratio, 1.3) << what << ": measured " << measured << " predicted " << predicted;
}

TEST(ImuSimulatorTest, WhiteNoiseErrorSpreadMatchesTheNoiseModel) {
  const double T = 2.0;
  const auto traj = make_room_trajectory(MotionStyle::kAggressive, T, 6);
  const int seeds = 200;
  ImuNoise noise;
  noise.gyroscope_noise_density = 2e-3;
  noise.accelerometer_noise_density = 0.0;
  noise.gyroscope_random_walk = 0.0;
  noise.accelerometer_random_walk = 0.0;
  {
    const ErrorSpread e = spread(*traj, noise, seeds);
    // Gyro-only: rotation error variance per axis = sigma_g^2 T.
    expect_ratio(e.rotation_variance, noise.gyroscope_noise_density * noise.gyroscope_noise_density * T,
                 "gyro white noise -> rotation");
    expect_ratio(e.gyro_white_sigma, noise.gyroscope_noise_density * std::sqrt(200.0),
                 "discrete gyro sigma");
    EXPECT_EQ(e.gyro_bias_variance, 0.0);
  }
  noise.gyroscope_noise_density = 0.0;
  noise.accelerometer_noise_density = 2e-2;
  {
    const ErrorSpread e = spread(*traj, noise, seeds);
    // Accel-only: position error variance per axis = sigma_a^2 T^3 / 3.
    const double s = noise.accelerometer_noise_density;
    expect_ratio(e.position_variance, s * s * T * T * T / 3.0, "accel white noise -> position");
    expect_ratio(e.accel_white_sigma, s * std::sqrt(200.0), "discrete accel sigma");
    EXPECT_LT(e.rotation_variance, 1e-24);
  }
}

TEST(ImuSimulatorTest, BiasRandomWalkSpreadMatchesTheNoiseModel) {
  const double T = 2.0;
  const auto traj = make_room_trajectory(MotionStyle::kHandheld, T, 9);
  ImuNoise noise;
  noise.gyroscope_noise_density = 0.0;
  noise.accelerometer_noise_density = 0.0;
  noise.gyroscope_random_walk = 5e-3;
  noise.accelerometer_random_walk = 0.0;
  const ErrorSpread e = spread(*traj, noise, 200);
  const double rw = noise.gyroscope_random_walk;
  // Bias after T: variance rw^2 T; rotation error from integrating it: rw^2 T^3 / 3.
  expect_ratio(e.gyro_bias_variance, rw * rw * T, "gyro bias random walk");
  expect_ratio(e.rotation_variance, rw * rw * T * T * T / 3.0, "gyro random walk -> rotation");
}

TEST(ImuSimulatorTest, InitialBiasesDrawnOrGiven) {
  const auto traj = make_room_trajectory(MotionStyle::kHandheld, 1.0, 2);
  ImuNoise quiet;
  quiet.gyroscope_noise_density = quiet.accelerometer_noise_density = 0.0;
  quiet.gyroscope_random_walk = quiet.accelerometer_random_walk = 0.0;
  // Drawn: the configured norms, different directions for different seeds, same for same seed.
  const SimulatedImu a = simulate_imu(*traj, quiet, 200.0, true, 1);
  const SimulatedImu b = simulate_imu(*traj, quiet, 200.0, true, 1);
  const SimulatedImu c = simulate_imu(*traj, quiet, 200.0, true, 2);
  EXPECT_NEAR(a.b_g[0].norm(), 0.01, 1e-12);
  EXPECT_NEAR(a.b_a[0].norm(), 0.05, 1e-12);
  EXPECT_EQ(a.b_g[0], b.b_g[0]);
  EXPECT_GT((a.b_g[0] - c.b_g[0]).norm(), 1e-4);
  // With zero noise densities the bias stays constant and enters the samples exactly.
  for (std::size_t k = 0; k < a.samples.size(); k += 10) {
    EXPECT_EQ(a.b_g[k], a.b_g[0]);
    const ImuSample ideal = ideal_imu_sample(traj->at(a.samples[k].t_ns), a.b_g[0], a.b_a[0]);
    EXPECT_EQ(a.samples[k].gyro, ideal.gyro);
    EXPECT_EQ(a.samples[k].accel, ideal.accel);
  }
  // Given constant biases, no noise.
  ImuSimOptions options = ImuSimOptions::noise_free(100.0);
  options.initial_b_g = Eigen::Vector3d(0.001, -0.002, 0.003);
  options.initial_b_a = Eigen::Vector3d(-0.1, 0.2, 0.05);
  const SimulatedImu given = simulate_imu(*traj, ImuNoise(), options);
  ASSERT_EQ(given.samples.size(), 101u);
  for (std::size_t k = 0; k < given.samples.size(); ++k) {
    EXPECT_EQ(given.b_g[k], options.initial_b_g);
    EXPECT_EQ(given.b_a[k], options.initial_b_a);
    EXPECT_NEAR((given.samples[k].gyro - traj->at(given.samples[k].t_ns).omega_b -
                 options.initial_b_g).norm(), 0.0, 1e-15);
  }
}

TEST(ImuSimulatorTest, RejectsBadInput) {
  const auto traj = make_room_trajectory(MotionStyle::kHandheld, 1.0, 2);
  EXPECT_THROW(simulate_imu(*traj, ImuNoise(), 0.0, true, 1), Error);
  EXPECT_THROW(simulate_imu(*traj, ImuNoise(), NAN, true, 1), Error);
  ImuNoise bad;
  bad.gyroscope_noise_density = -1.0;
  EXPECT_THROW(simulate_imu(*traj, bad, 200.0, true, 1), Error);
  ImuSimOptions options;
  options.initial_b_a = Eigen::Vector3d(NAN, 0, 0);
  options.random_initial_bias = false;
  EXPECT_THROW(simulate_imu(*traj, ImuNoise(), options), Error);
}

}  // namespace
}  // namespace geoflow
