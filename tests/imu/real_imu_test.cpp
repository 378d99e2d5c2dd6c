// Pre-integration and inertial initialisation on real IMU data: EuRoC V1_02_medium (ADIS16448,
// 200 Hz, first 40 s) against its ground-truth states (pose, velocity and biases at 40 Hz).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/so3.h"
#include "imu/imu_initialization.h"
#include "imu/imu_residual.h"
#include "imu/preintegration.h"
#include "io/euroc_csv.h"
#include "io/trajectory.h"

namespace geoflow {
namespace {

const std::string kRoot = GEOFLOW_SHARED_DIR "/data/euroc_v102_imu_groundtruth/mav0";
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kGtPeriodS = 0.025;  // gt0 is sampled at 40 Hz, on IMU sample times

struct RealData {
  ImuSamples imu;
  std::vector<GroundTruthState> gt;  // only the states inside the IMU's span
};

// Empty when the files are absent.
std::optional<RealData> load_real_data() {
  const std::string imu_path = kRoot + "/imu0/data.csv", gt_path = kRoot + "/gt0/data.csv";
  if (!std::filesystem::exists(imu_path) || !std::filesystem::exists(gt_path)) return std::nullopt;
  RealData d;
  d.imu = read_euroc_imu_csv(imu_path);
  for (const GroundTruthState& s : read_euroc_groundtruth(gt_path)) {
    if (s.t_ns >= d.imu.front().t_ns && s.t_ns <= d.imu.back().t_ns) d.gt.push_back(s);
  }
  return d;
}

#define REQUIRE_REAL_DATA(d)                                                    \
  const std::optional<RealData> d = load_real_data();                           \
  if (!d || d->gt.size() < 100) {                                              \
    GTEST_SKIP() << "EuRoC V1_02 IMU + ground truth not found under " << kRoot; \
  }

// EuRoC's world frame (the Vicon frame) has z up, aligned with gravity; imu_residual takes g_w.
const Eigen::Vector3d kGravityW(0.0, 0.0, -kGravityMagnitude);

ImuBias bias_of(const GroundTruthState& s) { return ImuBias{s.b_g, s.b_a}; }

// EuRoC's published ADIS16448 densities (the ImuNoise defaults) times `factor`.
ImuNoise euroc_noise(double factor) {
  ImuNoise n;
  n.gyroscope_noise_density *= factor;
  n.gyroscope_random_walk *= factor;
  n.accelerometer_noise_density *= factor;
  n.accelerometer_random_walk *= factor;
  return n;
}

// Chi-square quantile by Wilson-Hilferty (within 0.2 % of the exact value for k >= 9);
// z is the standard normal quantile (2.3263 for 99 %).
double chi2_quantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3);
}
// Smallest m with P(X <= m) >= p for X ~ Binomial(n, q).
int binomial_quantile(int n, double q, double p) {
  double term = std::pow(1.0 - q, n), cdf = term;
  int m = 0;
  while (cdf < p && m < n) {
    term *= static_cast<double>(n - m) / static_cast<double>(m + 1) * q / (1.0 - q);
    cdf += term;
    ++m;
  }
  return m;
}

constexpr double kZ99 = 2.3263, kZ005 = 2.5758;  // one-sided 99 %, two-sided 99 % (0.5 % tails)

struct WindowNees {
  std::vector<double> nees;      // 9-dof NEES per window
  double mean_rotation_nees = 0;  // 3-dof, rotation block alone
  double mean() const {
    double s = 0;
    for (double e : nees) s += e;
    return s / static_cast<double>(nees.size());
  }
};

// Non-overlapping windows of `gt_steps` ground-truth periods over the whole IMU span. Each is
// pre-integrated at the ground-truth bias of its first state, with the IMU clock shifted by
// imu_shift_ns (IMU time = GT time + shift), and compared with the ground-truth relative motion:
// the 9-dof residual [r_R, r_v, r_p] of imu_residual at the ground-truth states, weighted with
// the pre-integration covariance (which includes the bias random walk over the window).
WindowNees window_nees(const RealData& d, int gt_steps, const ImuNoise& noise, int64_t imu_shift_ns = 0) {
  WindowNees out;
  double rotation_sum = 0;
  for (size_t i = 0; i + static_cast<size_t>(gt_steps) < d.gt.size(); i += static_cast<size_t>(gt_steps)) {
    const GroundTruthState& a = d.gt[i];
    const GroundTruthState& b = d.gt[i + static_cast<size_t>(gt_steps)];
    const int64_t t0 = a.t_ns + imu_shift_ns, t1 = b.t_ns + imu_shift_ns;
    if (t0 < d.imu.front().t_ns || t1 > d.imu.back().t_ns) continue;
    PreintegratedImu pre(bias_of(a), noise);
    pre.add_samples(d.imu, t0, t1);
    const ImuState si{a.T_w_b, a.v_w, bias_of(a)}, sj{b.T_w_b, b.v_w, bias_of(a)};
    const Eigen::Matrix<double, 9, 1> r = imu_residual(pre, si, sj, kGravityW).head<9>();
    const Eigen::Matrix<double, 9, 9> P = pre.covariance().topLeftCorner<9, 9>();
    out.nees.push_back(r.dot(P.ldlt().solve(r)));
    rotation_sum += r.head<3>().dot(P.topLeftCorner<3, 3>().ldlt().solve(r.head<3>()));
  }
  out.mean_rotation_nees = rotation_sum / static_cast<double>(out.nees.size());
  return out;
}

// Measured on V1_02 (mean NEES per dof, 9 dof per window, IMU shift 0; windows above the
// chi2(9) 99 % quantile in brackets):
//   window   windows   EuRoC noise as published   x 10 (kNoiseInflation)
//   0.1 s      389            25.4                     0.254  (0)
//   0.2 s      194            36.6                     0.366  (0)
//   0.5 s       77            66.6                     0.666  (2)
//   1.0 s       38            88.0                     0.880  (1)
// The published densities are 25-88 times optimistic in variance on this flight. The residuals
// grow about linearly with the window (velocity ~0.03-0.04 m/s^2 x dt rms per axis, rotation
// ~1e-3 rad/s x dt at 1 s), i.e. slowly varying sensor errors (vibration, scale factor, bias
// changes the smooth ground-truth bias does not follow), not white noise; so one factor on the
// whole noise model cannot fit every window length. 10 (100 in variance) is the round factor
// that makes the model consistent at 1 s and conservative below (9 is the smallest that is not
// optimistic in the mean, but leaves 3 of 38 one-second windows above the 99 % quantile).
// VINS-type EuRoC configurations inflate these densities by similar or larger factors.
// No ground-truth noise term is added: the measured 0.1 s position residual (2.6e-4 m rms per
// axis, IMU errors included) shows the ground truth's relative position error over a window is
// far below the ~1 mm mocap noise one might add, and the ground-truth bias error is part of the
// slowly varying error the factor covers.
constexpr double kNoiseInflation = 10.0;

TEST(RealImu, PreintegrationMatchesGroundTruthUnderInflatedNoiseModel) {
  REQUIRE_REAL_DATA(d);
  // Window ends fall on ground-truth samples, which lie on IMU sample times (checked here).
  int64_t worst_gap = 0;
  for (const GroundTruthState& s : d->gt) {
    auto it = std::lower_bound(d->imu.begin(), d->imu.end(), s.t_ns,
                               [](const ImuSample& x, int64_t t) { return x.t_ns < t; });
    int64_t gap = it == d->imu.end() ? INT64_MAX : std::abs(it->t_ns - s.t_ns);
    if (it != d->imu.begin()) gap = std::min(gap, std::abs(std::prev(it)->t_ns - s.t_ns));
    worst_gap = std::max(worst_gap, gap);
  }
  EXPECT_LT(worst_gap, 1000) << "ground-truth times are not IMU sample times";

  const double q99_9dof = chi2_quantile(9, kZ99);
  for (int steps : {4, 8, 20, 40}) {
    const double seconds = steps * kGtPeriodS;
    const WindowNees raw = window_nees(*d, steps, euroc_noise(1.0));
    const WindowNees inflated = window_nees(*d, steps, euroc_noise(kNoiseInflation));
    const double n = static_cast<double>(inflated.nees.size());
    const double mean = inflated.mean();
    const double upper = chi2_quantile(9 * n, kZ005) / n, lower = chi2_quantile(9 * n, -kZ005) / n;
    const int above_count = static_cast<int>(std::count_if(inflated.nees.begin(), inflated.nees.end(),
                                                           [&](double e) { return e > q99_9dof; }));
    const double above = above_count / n;
    const int max_above = binomial_quantile(static_cast<int>(n), 0.01, 0.999);
    std::printf("window %.2f s: %zu windows, NEES/dof published noise %.2f, x%.0f %.3f "
                "(99%% band of the mean %.3f..%.3f), above the chi2(9) 99%% quantile %.1f %% (%d, at most %d)\n",
                seconds, inflated.nees.size(), raw.mean() / 9, kNoiseInflation, mean / 9, lower / 9,
                upper / 9, 100 * above, above_count, max_above);
    ASSERT_GE(inflated.nees.size(), 30u);
    // The inflated model is never optimistic: the mean NEES is below the chi2(9N) 99 % bound,
    // and no more windows exceed the chi2(9) 99 % quantile than a consistent model would put
    // there with probability 99.9 % (Binomial(N, 1 %)): no heavy tail either.
    EXPECT_LE(mean, upper) << seconds << " s windows";
    EXPECT_LE(above_count, max_above) << seconds << " s windows";
    // Where it is tightest (1 s) it is consistent, not merely conservative.
    if (steps == 40) {
      EXPECT_GE(mean, lower);
    }
    // As published it is optimistic at every window length (the reason for the factor).
    EXPECT_GT(raw.mean(), upper) << seconds << " s windows";
  }
}

// IMU-to-ground-truth clock offset: the shift minimising the rotation NEES of 0.2 s windows.
// Measured: -1.0 ms (IMU stamps ~1 ms early against the ground truth; rotation NEES/dof 14.1
// there against 25.1 unshifted, published noise). A fifth of an IMU period, and the 9-dof NEES
// barely cares (-3 % for 0.2 s windows, +13 % for 0.1 s ones, where the velocity residual gets
// worse), so the other tests use no shift.
TEST(RealImu, NoSignificantTimeOffsetBetweenImuAndGroundTruth) {
  REQUIRE_REAL_DATA(d);
  double best_cost = 1e300;
  int64_t best_shift = 0;
  for (int64_t shift = -5'000'000; shift <= 5'000'000; shift += 250'000) {
    const double cost = window_nees(*d, 8, euroc_noise(1.0), shift).mean_rotation_nees;
    if (cost < best_cost) {
      best_cost = cost;
      best_shift = shift;
    }
  }
  std::printf("best IMU shift %.2f ms (rotation NEES/dof %.2f)\n", 1e-6 * best_shift, best_cost / 3);
  EXPECT_LE(std::abs(best_shift), 2'500'000) << "IMU and ground truth are offset by >= half an IMU period";
}

// ---- Initialisation from ground-truth keyframe poses.

// EuRoC cam0's extrinsic T_BS (body = IMU) from its sensor.yaml, so the keyframes are camera
// poses with a real lever arm.
SE3 euroc_cam0_extrinsic() {
  Eigen::Matrix3d R;
  R << 0.0148655429818, -0.999880929698, 0.00414029679422,  //
      0.999557249008, 0.0149672133247, 0.025715529948,      //
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  return SE3(so3_normalize(R), Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949));
}

struct InitCase {
  std::vector<VisualInertialKeyframe> keyframes;
  std::vector<PreintegratedImu> preintegrations;
  std::vector<Eigen::Vector3d> true_velocities_vision;
  Eigen::Vector3d true_gravity_vision;
  Eigen::Vector3d true_gyro_bias;
};

// Keyframes every `period_steps` GT samples from index `first`, their camera poses mapped into
// a vision frame v: p_v = R_v_w p_w / true_scale + t_v_w (rotated off gravity, shifted, scaled),
// and the real IMU pre-integrated between them (at zero bias: the initialiser re-integrates).
InitCase make_case(const RealData& d, size_t first, int count, int period_steps, double true_scale,
                   const ImuNoise& noise) {
  const SE3 T_b_c = euroc_cam0_extrinsic();
  const Eigen::Matrix3d R_v_w = so3_exp(Eigen::Vector3d(0.3, -0.5, 1.2));
  const Eigen::Vector3d t_v_w(1.0, -2.0, 0.5);
  InitCase c;
  for (int k = 0; k < count; ++k) {
    const GroundTruthState& s = d.gt[first + static_cast<size_t>(k * period_steps)];
    const SE3 T_w_c = s.T_w_b * T_b_c;
    c.keyframes.push_back({s.t_ns, SE3(so3_normalize(R_v_w * T_w_c.rotation()),
                                       R_v_w * T_w_c.translation() / true_scale + t_v_w)});
    c.true_velocities_vision.push_back(R_v_w * s.v_w);
    if (k > 0) {
      PreintegratedImu pre(ImuBias(), noise);
      pre.add_samples(d.imu, c.keyframes[static_cast<size_t>(k - 1)].t_ns, s.t_ns);
      c.preintegrations.push_back(pre);
    }
  }
  c.true_gravity_vision = R_v_w * kGravityW;
  c.true_gyro_bias = d.gt[first].b_g;
  return c;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

struct InitErrors {
  double gravity_deg = 0, gyro_bias = 0, scale = 0, velocity_rms = 0;
};

InitErrors init_errors(const InitCase& c, const ImuInitResult& r) {
  InitErrors e;
  e.gravity_deg = angle_deg(r.gravity_w, c.true_gravity_vision);
  e.gyro_bias = (r.bias.b_g - c.true_gyro_bias).norm();
  double sq = 0;
  for (size_t k = 0; k < c.true_velocities_vision.size(); ++k) {
    sq += (r.velocities[k] - c.true_velocities_vision[k]).squaredNorm();
  }
  e.velocity_rms = std::sqrt(sq / static_cast<double>(c.true_velocities_vision.size()));
  return e;
}

// Keyframes every 0.25 s over 5 s (21 keyframes), at nine start times along the IMU span, the
// IMU pre-integrated with the x10 noise model. Measured worst cases are in each test's comment.
// Why these bounds:
//  - gravity < 1 deg: the accelerometer bias (0.14 m/s^2 here, prior 0 +- 0.1) alone could tilt
//    an unobserved gravity by 0.8 deg; the rotations of the window make them separable. (Over
//    3 s instead of 5 s the worst start reached 1.27 deg: too short on this flight.)
//  - gyroscope bias < 3e-3 rad/s (4 % of |b_g| = 0.079 rad/s): the ground-truth bias is a
//    smooth estimate, while the real gyro has motion-correlated errors of ~1e-3 rad/s (the
//    rotation residual of 1 s windows), which the one-bias initialiser absorbs.
//  - velocity rms < 0.05 m/s (the flight moves at up to ~1 m/s).
constexpr double kMaxGravityErrorDeg = 1.0;
constexpr double kMaxGyroBiasError = 3e-3;
constexpr double kMaxVelocityRms = 0.05;

std::vector<size_t> init_starts(const RealData& d, size_t span) {
  std::vector<size_t> starts;
  for (size_t first = 40; first + span < d.gt.size(); first += (d.gt.size() - span - 40) / 8) starts.push_back(first);
  return starts;
}

// Metric poses (a rig or depth): scale fixed at 1. Measured worst over the nine starts:
// gravity 0.68 deg, |b_g - b_g_gt| 1.95e-3 rad/s, velocity rms 0.0073 m/s. The accelerometer
// bias is only loosely recovered (y component 0.0-0.16 against 0.10), as expected over 5 s.
TEST(RealImu, InitializationFromMetricGroundTruthPoses) {
  REQUIRE_REAL_DATA(d);
  const int count = 21, period = 10;  // 0.25 s
  InitErrors worst;
  for (size_t first : init_starts(*d, count * period)) {
    const InitCase c = make_case(*d, first, count, period, 1.0, euroc_noise(kNoiseInflation));
    VisualInertialInitOptions o;
    o.T_b_c = euroc_cam0_extrinsic();
    o.fix_scale = true;
    o.vision_position_sigma = 0.001;  // ground-truth poses
    const ImuInitResult r = initialize_visual_inertial(c.keyframes, c.preintegrations, o);
    const double t = 1e-9 * static_cast<double>(c.keyframes.front().t_ns - d->imu.front().t_ns);
    ASSERT_TRUE(r.success) << "start " << t << " s: " << r.failure_reason;
    const InitErrors e = init_errors(c, r);
    std::printf("metric, start %5.2f s: gravity %.3f deg, |db_g| %.2e rad/s, velocity rms %.4f m/s, "
                "b_a %s (gt %.3f %.3f %.3f)\n",
                t, e.gravity_deg, e.gyro_bias, e.velocity_rms,
                (std::to_string(r.bias.b_a.x()) + " " + std::to_string(r.bias.b_a.y()) + " " +
                 std::to_string(r.bias.b_a.z())).c_str(),
                d->gt[first].b_a.x(), d->gt[first].b_a.y(), d->gt[first].b_a.z());
    EXPECT_LT(e.gravity_deg, kMaxGravityErrorDeg) << "start " << t << " s";
    EXPECT_LT(e.gyro_bias, kMaxGyroBiasError) << "start " << t << " s";
    EXPECT_LT(e.velocity_rms, kMaxVelocityRms) << "start " << t << " s";
    worst.gravity_deg = std::max(worst.gravity_deg, e.gravity_deg);
    worst.gyro_bias = std::max(worst.gyro_bias, e.gyro_bias);
    worst.velocity_rms = std::max(worst.velocity_rms, e.velocity_rms);
  }
  std::printf("metric worst: gravity %.3f deg, |db_g| %.2e rad/s, velocity rms %.4f m/s\n", worst.gravity_deg,
              worst.gyro_bias, worst.velocity_rms);
}

// Up-to-scale poses (monocular vision), in a frame rotated off gravity and scaled by 1/2.7.
// Measured worst over the nine starts: scale 2.33 % (the linear solve before the MAP: up to
// 7.3 %), gravity 0.62 deg, |b_g - b_g_gt| 1.95e-3 rad/s, velocity rms 0.030 m/s. Bound 4 %.
TEST(RealImu, InitializationFromUpToScaleGroundTruthPoses) {
  REQUIRE_REAL_DATA(d);
  const int count = 21, period = 10;
  const double true_scale = 2.7;
  InitErrors worst;
  for (size_t first : init_starts(*d, count * period)) {
    const InitCase c = make_case(*d, first, count, period, true_scale, euroc_noise(kNoiseInflation));
    VisualInertialInitOptions o;
    o.T_b_c = euroc_cam0_extrinsic();
    o.vision_position_sigma = 0.001;
    const ImuInitResult r = initialize_visual_inertial(c.keyframes, c.preintegrations, o);
    const double t = 1e-9 * static_cast<double>(c.keyframes.front().t_ns - d->imu.front().t_ns);
    ASSERT_TRUE(r.success) << "start " << t << " s: " << r.failure_reason;
    InitErrors e = init_errors(c, r);
    e.scale = std::abs(r.scale / true_scale - 1.0);
    std::printf("up to scale, start %5.2f s: scale error %.2f %% (linear %.2f %%), gravity %.3f deg, "
                "|db_g| %.2e rad/s, velocity rms %.4f m/s\n",
                t, 100 * e.scale, 100 * std::abs(r.scale_linear / true_scale - 1.0), e.gravity_deg, e.gyro_bias,
                e.velocity_rms);
    EXPECT_LT(e.scale, 0.04) << "start " << t << " s";
    EXPECT_LT(e.gravity_deg, kMaxGravityErrorDeg) << "start " << t << " s";
    EXPECT_LT(e.gyro_bias, kMaxGyroBiasError) << "start " << t << " s";
    EXPECT_LT(e.velocity_rms, kMaxVelocityRms) << "start " << t << " s";
    worst.scale = std::max(worst.scale, e.scale);
    worst.gravity_deg = std::max(worst.gravity_deg, e.gravity_deg);
    worst.gyro_bias = std::max(worst.gyro_bias, e.gyro_bias);
    worst.velocity_rms = std::max(worst.velocity_rms, e.velocity_rms);
  }
  std::printf("up-to-scale worst: scale %.2f %%, gravity %.3f deg, |db_g| %.2e rad/s, velocity rms %.4f m/s\n",
              100 * worst.scale, worst.gravity_deg, worst.gyro_bias, worst.velocity_rms);
}

}  // namespace
}  // namespace geoflow
