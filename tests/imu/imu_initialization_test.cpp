#include "imu/imu_initialization.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/analytic_motion.h"

namespace geoflow {
namespace {

using test::seconds_to_ns;

const Eigen::Vector3d kGyroBias(0.025, -0.02, 0.015);
const Eigen::Vector3d kAccelBias(0.06, -0.05, 0.04);

// Camera mounted looking forward (z_c = x_b), 6 cm lever arm.
SE3 camera_extrinsic() {
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return SE3(R_b_c, Eigen::Vector3d(0.05, -0.03, 0.02));
}

struct Scenario {
  std::vector<VisualInertialKeyframe> keyframes;
  std::vector<PreintegratedImu> preintegrations;
  double true_scale = 1.0;               // metric = true_scale * vision
  Eigen::Vector3d true_gravity_vision;   // gravity in the vision world frame
  std::vector<Eigen::Vector3d> true_velocities_vision;  // metric, vision world frame
  test::NoisyImu imu;
};

struct ScenarioConfig {
  test::AnalyticMotion motion = test::make_handheld_motion();
  double t_begin = 0.0, t_end = 3.0, keyframe_period = 0.2;
  bool monocular = true;
  double true_scale = 2.7;  // a monocular map is ~1/2.7 of metric here
  double position_noise_m = 0.002, rotation_noise_rad = 0.0005;
  uint64_t seed = 1;
  bool noisy_imu = true;
};

// Vision poses of the camera in the frame of the first camera (as monocular SLAM would
// start), scaled down for monocular, with small noise; noisy 200 Hz IMU, pre-integrated
// between keyframes at zero bias.
Scenario make_scenario(const ScenarioConfig& c) {
  Scenario s;
  const SE3 T_b_c = camera_extrinsic();
  const int64_t t0 = seconds_to_ns(c.t_begin), t1 = seconds_to_ns(c.t_end);
  const ImuNoise noise;  // ADIS16448
  if (c.noisy_imu) {
    s.imu = test::sample_noisy_imu(c.motion, t0, t1 + 20'000'000, 5'000'000, noise, kGyroBias,
                                   kAccelBias, c.seed);
  } else {
    s.imu.samples = test::sample_imu(c.motion, t0, t1 + 20'000'000, 5'000'000, kGyroBias, kAccelBias);
  }
  const SE3 T_v_W = (c.motion.at(c.t_begin).T_w_b * T_b_c).inverse();
  s.true_scale = c.monocular ? c.true_scale : 1.0;
  s.true_gravity_vision = T_v_W.rotation() * test::gravity_w();
  std::mt19937_64 rng(c.seed + 1000);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto gauss3 = [&]() { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  const int count = static_cast<int>(std::floor((c.t_end - c.t_begin) / c.keyframe_period + 1e-9)) + 1;
  for (int k = 0; k < count; ++k) {
    // Keyframe times off the IMU grid, as camera and IMU clocks are not aligned.
    const int64_t t_ns = t0 + seconds_to_ns(k * c.keyframe_period) + (k == 0 ? 0 : 1'234'567);
    const test::MotionState m = c.motion.at(test::ns_to_seconds(t_ns));
    const SE3 T_v_c = T_v_W * m.T_w_b * T_b_c;
    const Eigen::Matrix3d R = T_v_c.rotation() * so3_exp(c.rotation_noise_rad * gauss3());
    const Eigen::Vector3d p =
        (T_v_c.translation() + c.position_noise_m * gauss3()) / s.true_scale;
    s.keyframes.push_back({t_ns, SE3(R, p)});
    s.true_velocities_vision.push_back(T_v_W.rotation() * m.v_w);
  }
  for (size_t k = 0; k + 1 < s.keyframes.size(); ++k) {
    PreintegratedImu pre(ImuBias{}, noise);
    pre.add_samples(s.imu.samples, s.keyframes[k].t_ns, s.keyframes[k + 1].t_ns);
    s.preintegrations.push_back(pre);
  }
  return s;
}

VisualInertialInitOptions options_for(const ScenarioConfig& c) {
  VisualInertialInitOptions o;
  o.T_b_c = camera_extrinsic();
  o.fix_scale = !c.monocular;
  return o;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

struct Errors {
  double gravity_deg, scale_rel, gyro_bias_rel, accel_bias, velocity_rms;
};

Errors errors_of(const ImuInitResult& r, const Scenario& s) {
  Errors e;
  e.gravity_deg = angle_deg(r.gravity_w, s.true_gravity_vision);
  e.scale_rel = std::abs(r.scale / s.true_scale - 1.0);
  e.gyro_bias_rel = (r.bias.b_g - kGyroBias).norm() / kGyroBias.norm();
  e.accel_bias = (r.bias.b_a - kAccelBias).norm();
  double sum = 0.0;
  for (size_t k = 0; k < r.velocities.size(); ++k) {
    sum += (r.velocities[k] - s.true_velocities_vision[k]).squaredNorm();
  }
  e.velocity_rms = std::sqrt(sum / std::max<size_t>(1, r.velocities.size()));
  std::printf("gravity %.3f deg, scale %.3f %%, b_g %.2f %%, |b_a err| %.3f m/s^2, v rms %.3f m/s\n",
              e.gravity_deg, 100 * e.scale_rel, 100 * e.gyro_bias_rel, e.accel_bias, e.velocity_rms);
  return e;
}

void expect_accurate(const ImuInitResult& r, const Scenario& s) {
  ASSERT_TRUE(r.success) << r.failure_reason;
  ASSERT_EQ(r.velocities.size(), s.keyframes.size());
  const Errors e = errors_of(r, s);
  EXPECT_LT(e.gravity_deg, 1.0);
  EXPECT_LT(e.scale_rel, 0.02);
  EXPECT_LT(e.gyro_bias_rel, 0.10);
  EXPECT_LT(e.velocity_rms, 0.05);
  // R_w_g maps (0, 0, -|g|) to the gravity it reports.
  EXPECT_LT((r.R_w_g * Eigen::Vector3d(0, 0, -kGravityMagnitude) - r.gravity_w).norm(), 1e-9);
}

TEST(ImuInitialization, NoiseFreeDataGivesTheTruth) {
  ScenarioConfig c;
  c.position_noise_m = 0.0;
  c.rotation_noise_rad = 0.0;
  c.noisy_imu = false;
  const Scenario s = make_scenario(c);
  // Exact poses and (almost) no pull of the bias prior: the estimate is the truth.
  VisualInertialInitOptions o = options_for(c);
  o.vision_position_sigma = 0.0;
  o.accel_bias_prior_sigma = 100.0;
  o.gyro_bias_prior_sigma = 100.0;
  const ImuInitResult r = initialize_visual_inertial(s.keyframes, s.preintegrations, o);
  ASSERT_TRUE(r.success) << r.failure_reason;
  const Errors e = errors_of(r, s);
  EXPECT_LT(e.accel_bias, 1e-3);
  EXPECT_LT(e.gravity_deg, 0.01);
  EXPECT_LT(e.scale_rel, 1e-3);
  EXPECT_LT(e.gyro_bias_rel, 1e-3);
  EXPECT_LT(e.velocity_rms, 2e-3);
  // The linear solve alone (before the MAP) is close already.
  EXPECT_LT(std::abs(r.scale_linear / s.true_scale - 1.0), 0.02);
}

TEST(ImuInitialization, MonocularMovingStart) {
  for (uint64_t seed : {1, 2, 3}) {
    ScenarioConfig c;
    c.seed = seed;
    const Scenario s = make_scenario(c);
    const ImuInitResult r =
        initialize_visual_inertial(s.keyframes, s.preintegrations, options_for(c));
    SCOPED_TRACE(seed);
    expect_accurate(r, s);
  }
}

TEST(ImuInitialization, MonocularStationaryStart) {
  ScenarioConfig c;
  c.motion.stationary_start = true;
  c.motion.stationary_until_s = 1.0;
  c.motion.ramp_s = 0.8;
  c.t_end = 4.0;
  const Scenario s = make_scenario(c);
  // The rest at the start gives the gyro bias directly...
  const StationaryEstimate rest = detect_stationary_start(s.imu.samples);
  ASSERT_TRUE(rest.stationary) << rest.reason;
  EXPECT_LT((rest.gyro_bias - kGyroBias).norm(), 0.1 * kGyroBias.norm());
  // ...and the visual-inertial initialisation over the whole window agrees, with and without
  // that bias as its prior.
  VisualInertialInitOptions o = options_for(c);
  expect_accurate(initialize_visual_inertial(s.keyframes, s.preintegrations, o), s);
  o.prior_bias.b_g = rest.gyro_bias;
  o.gyro_bias_prior_sigma = 0.005;
  expect_accurate(initialize_visual_inertial(s.keyframes, s.preintegrations, o), s);
}

TEST(ImuInitialization, MetricPosesKeepScaleOne) {
  ScenarioConfig c;
  c.monocular = false;
  const Scenario s = make_scenario(c);
  const ImuInitResult r = initialize_visual_inertial(s.keyframes, s.preintegrations, options_for(c));
  expect_accurate(r, s);
  EXPECT_EQ(r.scale, 1.0);
}

TEST(ImuInitialization, MotionlessMonocularSequenceFails) {
  ScenarioConfig c;
  c.motion = test::AnalyticMotion();  // constant pose
  c.motion.pz.offset = 1.0;
  const Scenario s = make_scenario(c);
  VisualInertialInitOptions o = options_for(c);
  const ImuInitResult r = initialize_visual_inertial(s.keyframes, s.preintegrations, o);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.failure_reason.find("excitation"), std::string::npos) << r.failure_reason;
  // Without the excitation check the scale solve itself reports the failure.
  o.min_accel_excitation = 0.0;
  const ImuInitResult r2 = initialize_visual_inertial(s.keyframes, s.preintegrations, o);
  EXPECT_FALSE(r2.success);
  EXPECT_TRUE(r2.failure_reason.find("scale") != std::string::npos ||
              r2.failure_reason.find("degenerate") != std::string::npos)
      << r2.failure_reason;
  std::printf("motionless: \"%s\" / \"%s\"\n", r.failure_reason.c_str(), r2.failure_reason.c_str());
  // The gyro bias is still observable from the rotations alone.
  EXPECT_LT((r2.bias.b_g - kGyroBias).norm(), 0.1 * kGyroBias.norm());
  // Metric poses need no translation: gravity and the biases still come out.
  ScenarioConfig cm = c;
  cm.monocular = false;
  const Scenario sm = make_scenario(cm);
  const ImuInitResult rm =
      initialize_visual_inertial(sm.keyframes, sm.preintegrations, options_for(cm));
  ASSERT_TRUE(rm.success) << rm.failure_reason;
  EXPECT_LT(angle_deg(rm.gravity_w, sm.true_gravity_vision), 1.0);
}

TEST(ImuInitialization, InconsistentScaleIsReported) {
  // Vision positions mirrored through the origin: the scale that fits them is negative.
  ScenarioConfig c;
  c.position_noise_m = 0.0;
  Scenario s = make_scenario(c);
  for (VisualInertialKeyframe& kf : s.keyframes) kf.T_w_c.translation() *= -1.0;
  const ImuInitResult r = initialize_visual_inertial(s.keyframes, s.preintegrations, options_for(c));
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.failure_reason.empty());
  std::printf("mirrored: \"%s\"\n", r.failure_reason.c_str());
}

TEST(ImuInitialization, RefinementWithMoreKeyframes) {
  ScenarioConfig c;
  c.t_end = 5.0;
  const Scenario all = make_scenario(c);
  // First initialisation on the first 2 s (11 keyframes), then refine on all 26.
  const size_t first_count = 11;
  const std::vector<VisualInertialKeyframe> kf_first(all.keyframes.begin(),
                                                     all.keyframes.begin() + first_count);
  const std::vector<PreintegratedImu> pre_first(all.preintegrations.begin(),
                                                all.preintegrations.begin() + first_count - 1);
  const ImuInitResult first = initialize_visual_inertial(kf_first, pre_first, options_for(c));
  ASSERT_TRUE(first.success) << first.failure_reason;
  const ImuInitResult refined = refine_visual_inertial(all.keyframes, all.preintegrations, first,
                                                       options_for(c));
  expect_accurate(refined, all);
  const Errors e_first = errors_of(first, all);
  const Errors e_refined = errors_of(refined, all);
  EXPECT_LT(e_refined.scale_rel, std::max(0.01, e_first.scale_rel));
  // Refining from no velocities at all works too.
  ImuInitResult bare = first;
  bare.velocities.clear();
  expect_accurate(refine_visual_inertial(all.keyframes, all.preintegrations, bare, options_for(c)),
                  all);
}

TEST(ImuInitialization, InputChecks) {
  ScenarioConfig c;
  const Scenario s = make_scenario(c);
  const VisualInertialInitOptions o = options_for(c);
  // Too few keyframes or too short a window: failure, not an exception.
  const std::vector<VisualInertialKeyframe> kf3(s.keyframes.begin(), s.keyframes.begin() + 3);
  const std::vector<PreintegratedImu> pre3(s.preintegrations.begin(), s.preintegrations.begin() + 2);
  const ImuInitResult few = initialize_visual_inertial(kf3, pre3, o);
  EXPECT_FALSE(few.success);
  EXPECT_NE(few.failure_reason.find("keyframes"), std::string::npos);
  EXPECT_FALSE(initialize_visual_inertial({}, {}, o).success);
  // Mismatched inputs are a caller error.
  EXPECT_THROW(initialize_visual_inertial(s.keyframes, pre3, o), Error);
  std::vector<PreintegratedImu> shifted = s.preintegrations;
  std::swap(shifted[0], shifted[1]);
  std::vector<VisualInertialKeyframe> uneven = s.keyframes;
  uneven[1].t_ns += 50'000'000;  // keyframe time no longer matches its pre-integration
  EXPECT_THROW(initialize_visual_inertial(uneven, s.preintegrations, o), Error);
}

}  // namespace
}  // namespace geoflow
