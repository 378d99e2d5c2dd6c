#include "mapping/initializer.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "geometry/so3.h"
#include "geometry/triangulation.h"
#include "geometry/umeyama.h"
#include "mapping/local_mapper.h"
#include "mapping/sim_frames.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

constexpr double kRadToDeg = 57.29577951308232;

FeatureScenario make_scenario(Rig rig, double seconds, double rate_hz, uint64_t seed,
                              MotionStyle motion = MotionStyle::kHandheld) {
  FeatureScenarioOptions o;
  o.rig = std::move(rig);
  o.seconds = seconds;
  o.keyframe_rate_hz = rate_hz;
  o.num_landmarks = 800;
  o.observation.pixel_noise_sigma = 0.5;
  o.seed = seed;
  o.motion = motion;
  return make_feature_scenario(o);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Median relative error of the map points against the landmarks, both in the first body frame,
// after scaling the map by `scale`.
double point_error(const Map& map, const FeatureScenario& s, double scale) {
  const SE3 T_b0_w = s.keyframes[0].T_w_b.inverse();
  std::vector<double> rel;
  for (MapPointId pid : map.point_ids()) {
    const MapPoint& p = *map.point(pid);
    const Eigen::Vector3d truth = T_b0_w * s.landmarks_w[static_cast<std::size_t>(test::landmark_of(map, p))];
    rel.push_back((scale * p.P_w - truth).norm() / truth.norm());
  }
  return median(rel);
}

TEST(InitializerTest, StereoStartsMetricFromTheFirstFrame) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 1.0, 10.0, 31);
  auto rig = std::make_shared<Rig>(s.rig);
  test::SyntheticDescriptors descriptors(s.landmarks_w.size(), 3);
  Initializer init(rig, nullptr);
  EXPECT_TRUE(init.metric_capable());
  Map map;
  map.set_rig(rig);
  const InitializationResult r = init.add_frame(test::make_frame(s, 0, &descriptors, {}), {}, &map);
  ASSERT_TRUE(r.initialized) << r.status;
  EXPECT_TRUE(r.metric);
  ASSERT_EQ(r.keyframes.size(), 1u);
  EXPECT_LT(map.keyframe(r.keyframes[0])->T_w_b.log().norm(), 1e-12);  // world = first body frame
  EXPECT_GT(r.num_points, 100);
  EXPECT_EQ(static_cast<int>(map.num_points()), r.num_points);
  EXPECT_LT(point_error(map, s, 1.0), 0.05);  // 11 cm baseline, points at 2-6 m
}

TEST(InitializerTest, RgbdStartsFromDepth) {
  const FeatureScenario s = make_scenario(make_mono_pinhole_rig(), 1.0, 10.0, 32);
  auto rig = std::make_shared<Rig>(s.rig);
  Initializer init(rig, nullptr);
  EXPECT_FALSE(init.metric_capable());
  Frame f = test::make_frame(s, 0, nullptr, {});
  // Depth along the camera axis of every keypoint's landmark.
  const SE3 T_c_w = (s.keyframes[0].T_w_b * s.rig.T_b_c(0)).inverse();
  for (std::size_t i = 0; i < f.cameras[0].size(); ++i) {
    const int landmark = static_cast<int>(f.cameras[0].track_ids[i] % 10'000'000);
    f.cameras[0].depth[i] = static_cast<float>((T_c_w * s.landmarks_w[static_cast<std::size_t>(landmark)]).z());
  }
  Map map;
  map.set_rig(rig);
  const InitializationResult r = init.add_frame(f, {}, &map);
  ASSERT_TRUE(r.initialized) << r.status;
  EXPECT_TRUE(r.metric);
  EXPECT_EQ(r.num_points, static_cast<int>(f.cameras[0].size()));
  EXPECT_LT(point_error(map, s, 1.0), 0.003);  // 0.5 px of bearing noise
}

struct MonoInit {
  InitializationResult result;
  int frame = -1;  // the simulated keyframe it succeeded at
};

MonoInit initialise_mono(const FeatureScenario& s, const std::shared_ptr<Rig>& rig, bool use_imu,
                         Map* map) {
  InitializerOptions o;
  o.use_imu = use_imu;
  o.imu_noise = s.noise;
  Initializer init(rig, nullptr, o);
  MonoInit m;
  for (int k = 0; k < static_cast<int>(s.keyframes.size()); ++k) {
    const int64_t t_prev = k == 0 ? s.keyframes[0].t_ns - 50'000'000 : s.keyframes[static_cast<std::size_t>(k - 1)].t_ns;
    const ImuSamples imu = use_imu ? test::imu_between(s, t_prev, s.keyframes[static_cast<std::size_t>(k)].t_ns) : ImuSamples();
    test::FrameOptions fo;
    fo.with_imu = false;
    m.result = init.add_frame(test::make_frame(s, k, nullptr, fo), imu, map);
    if (m.result.initialized) {
      m.frame = k;
      break;
    }
  }
  return m;
}

void check_two_view(const FeatureScenario& s, const Map& map, const MonoInit& m) {
  ASSERT_TRUE(m.result.initialized) << m.result.status;
  EXPECT_FALSE(m.result.metric);
  ASSERT_EQ(m.result.keyframes.size(), 2u);
  const KeyFrame& k0 = *map.keyframe(m.result.keyframes[0]);
  const KeyFrame& k1 = *map.keyframe(m.result.keyframes[1]);
  EXPECT_LT(k0.T_w_b.log().norm(), 1e-12);
  std::size_t ref = 0;
  while (s.keyframes[ref].t_ns != k0.t_ns) ++ref;
  const SE3 truth = s.keyframes[ref].T_w_b.inverse() * s.keyframes[static_cast<std::size_t>(m.frame)].T_w_b;
  const double rot = so3_log(Eigen::Matrix3d(truth.rotation().transpose() * k1.T_w_b.rotation())).norm() * kRadToDeg;
  // Camera-centre displacement: the body one mixes the unknown scale with the metric lever arm.
  const SE3& T_b_c = s.rig.T_b_c(0);
  const Eigen::Vector3d d_true = (truth * T_b_c).translation() - T_b_c.translation();
  const Eigen::Vector3d d_map = (k1.T_w_b * T_b_c).translation() - T_b_c.translation();
  const double dir = angle_between(d_true, d_map) * kRadToDeg;
  std::printf("initialised at keyframe %d (reference %zu, %.2f s): %d points, rotation error %.3f deg, "
              "direction error %.2f deg; %s\n",
              m.frame, ref, 1e-9 * static_cast<double>(k1.t_ns - s.keyframes[0].t_ns), m.result.num_points, rot,
              dir, m.result.status.c_str());
  EXPECT_LT(rot, 0.3);
  EXPECT_LT(dir, 5.0);
  EXPECT_GT(m.result.num_points, 50);
}

TEST(InitializerTest, MonoTwoViewWithoutImu) {
  const FeatureScenario s = make_scenario(make_mono_pinhole_rig(), 4.0, 10.0, 33);
  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  check_two_view(s, map, initialise_mono(s, rig, false, &map));
}

TEST(InitializerTest, MonoTwoViewWithGyroPrior) {
  const FeatureScenario s = make_scenario(make_mono_pinhole_rig(), 4.0, 10.0, 34);
  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  check_two_view(s, map, initialise_mono(s, rig, true, &map));
}

// Monocular visual-inertial: two-view start up to scale, then keyframes (with tracker-like poses
// in the map's frame) through the local mapper, whose IMU initialisation must make the map
// metric and gravity-aligned. Aggressive motion (about 2 m/s, no static start): the gentle
// handheld start leaves the scale only a few per cent certain after 5 s (see the report).
TEST(InitializerTest, MonoInertialRecoversScaleAndGravity) {
  const FeatureScenario s = make_scenario(make_mono_pinhole_rig(), 7.0, 10.0, 35, MotionStyle::kAggressive);
  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  const MonoInit m = initialise_mono(s, rig, true, &map);
  ASSERT_TRUE(m.result.initialized) << m.result.status;

  LocalMapperOptions options;
  options.imu_init_min_keyframes = 8;
  LocalMapper mapper(&map, rig, nullptr, options);
  for (KeyFrameId id : m.result.keyframes) mapper.process_keyframe(id);

  // The map frame in terms of the truth: the reference body frame, scaled about the reference
  // camera centre by the initial scale; then every IMU re-alignment.
  const SE3& T_b_c = s.rig.T_b_c(0);
  const KeyFrame& k0 = *map.keyframe(m.result.keyframes[0]);
  std::size_t ref = 0;
  while (s.keyframes[ref].t_ns != k0.t_ns) ++ref;
  const SE3 T_b0_w = s.keyframes[ref].T_w_b.inverse();
  const Eigen::Vector3d c1 = T_b_c.translation();
  const Eigen::Vector3d c2_true = (T_b0_w * s.keyframes[static_cast<std::size_t>(m.frame)].T_w_b * T_b_c).translation();
  const Eigen::Vector3d c2_map = (map.keyframe(m.result.keyframes[1])->T_w_b * T_b_c).translation();
  const double lambda = (c2_map - c1).norm() / (c2_true - c1).norm();
  std::vector<ImuInitializationEvent> events;
  auto to_map = [&](const SE3& T_w_b) {
    const SE3 T_b0_c = T_b0_w * T_w_b * T_b_c;
    SE3 T = SE3(T_b0_c.quaternion(), c1 + lambda * (T_b0_c.translation() - c1)) * T_b_c.inverse();
    for (const ImuInitializationEvent& e : events) T = e.transform_pose(T);
    return T;
  };

  int last = m.frame;
  for (int k = m.frame + 2; k < static_cast<int>(s.keyframes.size()); k += 2) {
    test::FrameOptions fo;
    fo.imu_from = last;
    Frame f = test::make_frame(s, k, nullptr, fo);
    f.T_w_b = to_map(s.keyframes[static_cast<std::size_t>(k)].T_w_b);
    const KeyFrame& newest = *map.keyframe(map.newest_keyframe());
    f.v_w = newest.v_w;
    f.bias = newest.bias;
    test::attach_known_points(map, &f);
    mapper.insert_keyframe(f);
    last = k;
    const std::optional<ImuInitializationEvent> e = mapper.last_imu_initialization();
    if (e && e->generation > static_cast<int>(events.size())) events.push_back(*e);
  }
  ASSERT_TRUE(mapper.imu_initialized()) << mapper.stats().last_imu_init_message;

  std::vector<Eigen::Vector3d> in_map, in_truth;
  for (KeyFrameId id : map.keyframe_ids()) {
    const KeyFrame& kf = *map.keyframe(id);
    std::size_t k = 0;
    while (s.keyframes[k].t_ns != kf.t_ns) ++k;
    in_map.push_back((kf.T_w_b * T_b_c).translation());
    in_truth.push_back((s.keyframes[k].T_w_b * T_b_c).translation());
  }
  const AlignmentResult a = align_umeyama(in_map, in_truth, true);
  const double gravity_deg =
      angle_between(a.transform.T_target_source.rotation() * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()) * kRadToDeg;
  std::printf("mono VI: initial scale %.3f, %zu keyframes, %d IMU alignments; scale error %.2f %%, gravity "
              "error %.3f deg, rmse %.4f m\n",
              lambda, in_map.size(), mapper.imu_generation(), 100.0 * (a.transform.scale - 1.0), gravity_deg, a.rmse);
  EXPECT_LT(std::abs(a.transform.scale - 1.0), 0.02);
  EXPECT_LT(gravity_deg, 1.0);
  EXPECT_GT(std::abs(lambda - 1.0), 0.05);  // the up-to-scale start really was off
}

// A stereo rig started from motion (metric start disabled) is up to scale: the local mapper
// must not mix in metric cross-camera points until the IMU gives the scale.
TEST(InitializerTest, OverlappingRigStartedFromMotionStaysUpToScale) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 3.5, 10.0, 37);
  auto rig = std::make_shared<Rig>(s.rig);
  test::SyntheticDescriptors descriptors(s.landmarks_w.size(), 8);
  InitializerOptions o;
  o.allow_metric = false;
  o.use_imu = false;
  Initializer init(rig, nullptr, o);
  Map map;
  map.set_rig(rig);
  InitializationResult r;
  int k = 0;
  for (; k < static_cast<int>(s.keyframes.size()) && !r.initialized; ++k) {
    test::FrameOptions fo;
    fo.with_imu = false;
    r = init.add_frame(test::make_frame(s, k, &descriptors, fo), {}, &map);
  }
  ASSERT_TRUE(r.initialized) << r.status;
  EXPECT_FALSE(r.metric);
  LocalMapperOptions options;
  options.use_imu = false;
  options.metric = r.metric;
  LocalMapper mapper(&map, rig, nullptr, options);
  mapper.process_keyframe(r.keyframes.back());
  for (; k < static_cast<int>(s.keyframes.size()); k += 2) {
    test::FrameOptions fo;
    fo.with_imu = false;
    Frame f = test::make_frame(s, k, &descriptors, fo);
    // Pose in the map's frame: unknown scale, so the tracker's guess is a visual one; here the
    // truth's direction is irrelevant, only that no cross-camera point appears.
    f.T_w_b = map.keyframe(map.newest_keyframe())->T_w_b;
    test::attach_known_points(map, &f);
    mapper.insert_keyframe(f);
    EXPECT_EQ(mapper.stats().last_triangulation.cross_camera_points, 0);
  }
  EXPECT_FALSE(mapper.metric());
}

// Stereo visual-inertial: metric start in the first body frame, then the IMU initialisation
// (scale fixed) rotates the map so gravity is -z.
TEST(InitializerTest, StereoInertialAlignsGravity) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 4.0, 5.0, 36, MotionStyle::kAggressive);
  auto rig = std::make_shared<Rig>(s.rig);
  test::SyntheticDescriptors descriptors(s.landmarks_w.size(), 7);
  Map map;
  map.set_rig(rig);
  Initializer init(rig, nullptr);
  const InitializationResult r = init.add_frame(test::make_frame(s, 0, &descriptors, {}), {}, &map);
  ASSERT_TRUE(r.initialized && r.metric) << r.status;
  const double tilt_deg = angle_between(s.keyframes[0].T_w_b.rotation().transpose() * Eigen::Vector3d::UnitZ(),
                                        Eigen::Vector3d::UnitZ()) * kRadToDeg;

  LocalMapper mapper(&map, rig, nullptr, LocalMapperOptions());
  EXPECT_TRUE(mapper.metric());
  mapper.process_keyframe(r.keyframes[0]);
  const SE3 T_b0_w = s.keyframes[0].T_w_b.inverse();
  std::vector<ImuInitializationEvent> events;
  for (int k = 1; k < static_cast<int>(s.keyframes.size()); ++k) {
    Frame f = test::make_frame(s, k, &descriptors, {});
    SE3 T = T_b0_w * s.keyframes[static_cast<std::size_t>(k)].T_w_b;
    for (const ImuInitializationEvent& e : events) T = e.transform_pose(T);
    f.T_w_b = T;
    const KeyFrame& newest = *map.keyframe(map.newest_keyframe());
    f.v_w = newest.v_w;
    f.bias = newest.bias;
    test::attach_known_points(map, &f);
    mapper.insert_keyframe(f);
    const std::optional<ImuInitializationEvent> e = mapper.last_imu_initialization();
    if (e && e->generation > static_cast<int>(events.size())) events.push_back(*e);
  }
  ASSERT_TRUE(mapper.imu_initialized()) << mapper.stats().last_imu_init_message;
  EXPECT_EQ(mapper.imu_generation(), 1);  // metric: no later re-alignment
  EXPECT_DOUBLE_EQ(events.front().scale, 1.0);

  std::vector<Eigen::Vector3d> in_map, in_truth;
  for (KeyFrameId id : map.keyframe_ids()) {
    const KeyFrame& kf = *map.keyframe(id);
    std::size_t k = 0;
    while (s.keyframes[k].t_ns != kf.t_ns) ++k;
    in_map.push_back(kf.T_w_b.translation());
    in_truth.push_back(s.keyframes[k].T_w_b.translation());
  }
  const AlignmentResult a = align_umeyama(in_map, in_truth, true);
  const double gravity_deg =
      angle_between(a.transform.T_target_source.rotation() * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()) * kRadToDeg;
  std::printf("stereo VI: first body frame tilted %.2f deg; %zu keyframes; scale error %.2f %%, gravity error "
              "%.3f deg, rmse %.4f m\n",
              tilt_deg, in_map.size(), 100.0 * (a.transform.scale - 1.0), gravity_deg, a.rmse);
  EXPECT_GT(tilt_deg, 2.0);  // the alignment had something to do
  EXPECT_LT(gravity_deg, 1.0);
  EXPECT_LT(std::abs(a.transform.scale - 1.0), 0.01);
  EXPECT_LT(a.rmse, 0.01);
}

}  // namespace
}  // namespace geoflow
