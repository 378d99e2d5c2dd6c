#include "mapping/local_mapper.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <set>

#include "common/error.h"
#include "mapping/sim_frames.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

struct RunResult {
  double max_position_error = 0.0;
  double mean_position_error = 0.0;
  double max_rotation_error_deg = 0.0;
  double input_mean_position_error = 0.0;
  std::size_t keyframes = 0;
  std::size_t points = 0;
  LocalMappingStats stats;
  double seconds = 0.0;
  int outlier_links = 0;  // observations flagged outliers by the simulator still linked
  int links = 0;
  double point_error_median = 0.0;
  double max_keyframe_gap_s = 0.0;  // between consecutive good keyframes
  std::size_t max_pending_after_wait = 0;  // with a backlog: queue_size() once the wait returned
};

FeatureScenario make_scenario(Rig rig, double seconds, double outliers, uint64_t seed) {
  FeatureScenarioOptions o;
  o.rig = std::move(rig);
  o.seconds = seconds;
  o.keyframe_rate_hz = 5.0;
  o.num_landmarks = 800;
  o.observation.pixel_noise_sigma = 0.5;
  o.observation.outlier_fraction = outliers;
  o.seed = seed;
  return make_feature_scenario(o);
}

// Feeds every simulated keyframe as a tracked frame with a perturbed pose (the tracker's
// estimate) to the local mapper; the first keyframe is the true one and fixed (the map origin).
// backlog > 0: after each keyframe, wait_until_pending_below(backlog) as the system does before
// handing over the next one.
// backlog: wait before each insertion (run.mapping_backlog); wait_for_local_ba: after each
// insertion, wait until local BA has run on the keyframe (run.wait_for_local_ba).
RunResult run_sequence(const FeatureScenario& s, LocalMapperOptions options, double position_noise,
                       double rotation_noise, std::size_t backlog = 0, bool wait_for_local_ba = false) {
  auto rig = std::make_shared<Rig>(s.rig);
  test::SyntheticDescriptors descriptors(s.landmarks_w.size(), 11);
  Map map;
  map.set_rig(rig);
  LocalMapper mapper(&map, rig, nullptr, options);
  if (options.use_imu) mapper.set_imu_initialized(true);  // the simulator's world is gravity-aligned
  test::FrameOptions fo;
  fo.position_noise = position_noise;
  fo.rotation_noise = rotation_noise;
  fo.with_imu = options.use_imu;
  RunResult r;
  const auto start = std::chrono::steady_clock::now();
  double input_error = 0.0;
  // Which sim observation each keyframe keypoint came from (for the outlier check).
  std::map<std::pair<KeyFrameId, int>, std::vector<bool>> is_outlier;
  for (int k = 0; k < static_cast<int>(s.keyframes.size()); ++k) {
    Frame f = test::make_frame(s, k, &descriptors, k == 0 ? test::FrameOptions{} : fo);
    if (k == 0) {
      f.imu_from_keyframe.reset();
      // The origin's IMU state as an initialisation would have estimated it.
      f.bias.b_g = s.keyframe_b_g[0];
      f.bias.b_a = s.keyframe_b_a[0];
    }
    // The tracker's velocity and bias guesses: the previous keyframe's estimates.
    {
      // Realtime: the mapper thread writes the map meanwhile.
      std::lock_guard<std::mutex> lock(map.update_mutex());
      if (k > 0) {
        const KeyFrame& last = *map.keyframe(map.newest_keyframe());
        f.v_w = last.v_w;
        f.bias = last.bias;
      }
      test::attach_known_points(map, &f);
    }
    input_error += (f.T_w_b.translation() - s.keyframes[static_cast<std::size_t>(k)].T_w_b.translation()).norm();
    std::vector<std::vector<bool>> flags(s.rig.size());
    for (const FeatureObservation& o : s.observations) {
      if (o.keyframe == k) flags[static_cast<std::size_t>(o.camera)].push_back(o.is_outlier);
    }
    const KeyFrameId id = [&] {
      if (k == 0) {
        // The map origin: fixed at the truth.
        KeyFrameBuilder builder(rig, nullptr);
        std::unique_ptr<KeyFrame> kf = builder.build(f);
        kf->fixed = true;
        KeyFrameId first;
        {
          std::lock_guard<std::mutex> lock(map.update_mutex());
          first = map.add_keyframe(std::move(kf));
        }
        mapper.process_keyframe(first);
        return first;
      }
      return mapper.insert_keyframe(f);
    }();
    for (std::size_t c = 0; c < flags.size(); ++c) is_outlier[{id, static_cast<int>(c)}] = flags[c];
    if (wait_for_local_ba) {
      EXPECT_GE(mapper.wait_until_mapped(id), 0.0);
    }
    if (backlog > 0) {
      mapper.wait_until_pending_below(backlog);
      r.max_pending_after_wait = std::max(r.max_pending_after_wait, mapper.queue_size());
    }
  }
  mapper.wait_until_idle();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.input_mean_position_error = input_error / static_cast<double>(s.keyframes.size());
  const std::vector<KeyFrameId> ids = map.keyframe_ids();
  for (KeyFrameId id : ids) {
    const KeyFrame& kf = *map.keyframe(id);
    // Keyframe times are the simulator's: find its index.
    std::size_t k = 0;
    while (s.keyframes[k].t_ns != kf.t_ns) ++k;
    const SE3& truth = s.keyframes[k].T_w_b;
    const double e = (kf.T_w_b.translation() - truth.translation()).norm();
    r.max_position_error = std::max(r.max_position_error, e);
    r.mean_position_error += e / static_cast<double>(ids.size());
    r.max_rotation_error_deg = std::max(
        r.max_rotation_error_deg, so3_log(truth.quaternion().inverse() * kf.T_w_b.quaternion()).norm() * 57.29577951);
    for (std::size_t c = 0; c < kf.cameras.size(); ++c) {
      const std::vector<bool>& flags = is_outlier[{id, static_cast<int>(c)}];
      for (std::size_t i = 0; i < kf.cameras[c].size() && i < flags.size(); ++i) {
        if (kf.cameras[c].point_ids[i] == kNoMapPoint) continue;
        ++r.links;
        r.outlier_links += flags[i] ? 1 : 0;
      }
    }
  }
  std::vector<double> errors;
  for (MapPointId pid : map.point_ids()) {
    const MapPoint& p = *map.point(pid);
    errors.push_back((p.P_w - s.landmarks_w[static_cast<std::size_t>(test::landmark_of(map, p))]).norm());
  }
  std::sort(errors.begin(), errors.end());
  r.point_error_median = errors.empty() ? 0.0 : errors[errors.size() / 2];
  for (std::size_t i = 1; i < ids.size(); ++i) {
    r.max_keyframe_gap_s = std::max(r.max_keyframe_gap_s, 1e-9 * static_cast<double>(map.keyframe(ids[i])->t_ns - map.keyframe(ids[i - 1])->t_ns));
  }
  r.keyframes = ids.size();
  r.points = map.num_points();
  r.stats = mapper.stats();
  std::printf("keyframes %zu/%zu points %zu; input mean %.4f m -> mean %.4f max %.4f m, rot max %.3f deg; "
              "point median %.4f m; links %d outlier links %d; culled kf %lld pts %lld; last BA %.1f ms; %.2f s\n",
              r.keyframes, s.keyframes.size(), r.points, r.input_mean_position_error, r.mean_position_error,
              r.max_position_error, r.max_rotation_error_deg, r.point_error_median, r.links, r.outlier_links,
              static_cast<long long>(r.stats.total_culled_keyframes), static_cast<long long>(r.stats.total_culled_points),
              r.stats.last_local_ba_ms, r.seconds);
  return r;
}

TEST(LocalMapperTest, StereoInertialKeepsKeyframesWithinACentimetre) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 4.0, 0.0, 21);
  LocalMapperOptions options;
  options.cull_keyframes = false;
  const RunResult r = run_sequence(s, options, 0.02, 0.005);
  EXPECT_GT(r.input_mean_position_error, 0.025);
  EXPECT_LT(r.max_position_error, 0.01);
  EXPECT_LT(r.max_rotation_error_deg, 0.2);
  EXPECT_EQ(r.keyframes, s.keyframes.size());
  EXPECT_GT(r.points, 150u);
  EXPECT_GT(r.stats.last_ba.num_used, 1000);
  EXPECT_GT(r.stats.last_local_ba_ms, 0.0);
}

TEST(LocalMapperTest, VisualOnlyStereoAndKeyframeCulling) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 4.0, 0.0, 22);
  LocalMapperOptions options;
  options.use_imu = false;
  const RunResult r = run_sequence(s, options, 0.02, 0.005);
  EXPECT_LT(r.max_position_error, 0.01);
  // The static start gives identical keyframes: culled, all but the protected ones.
  EXPECT_GT(r.stats.total_culled_keyframes, 5);
  EXPECT_LT(r.keyframes, s.keyframes.size());
}

TEST(LocalMapperTest, InertialCullingKeepsTheImuChainWithinHalfASecond) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 4.0, 0.0, 23);
  LocalMapperOptions options;
  const RunResult r = run_sequence(s, options, 0.02, 0.005);
  EXPECT_LT(r.max_position_error, 0.01);
  EXPECT_GT(r.stats.total_culled_keyframes, 5);
  EXPECT_LE(r.max_keyframe_gap_s, options.max_imu_keyframe_gap_s + 1e-9);
}

// The mapping thread as the system runs it: the tracker waits for local BA on each keyframe it
// hands over (run.wait_for_local_ba), so the thread's map is the deterministic one. (Without the
// wait, keyframes inserted as fast as they come on a loaded machine get the velocity and bias
// guesses of keyframes not mapped yet: 0.41 m once in 45 runs beside two other copies of the test.)
TEST(LocalMapperTest, RealtimeThreadWaitedForGivesTheDeterministicMap) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 3.0, 0.0, 25);
  LocalMapperOptions options;
  const RunResult deterministic = run_sequence(s, options, 0.02, 0.005);
  options.realtime = true;
  const RunResult r = run_sequence(s, options, 0.02, 0.005, 0, true);
  EXPECT_EQ(r.stats.keyframes_processed, static_cast<int64_t>(s.keyframes.size()));
  EXPECT_LT(r.max_position_error, 0.01);
  EXPECT_EQ(r.keyframes, deterministic.keyframes);
  EXPECT_NEAR(r.mean_position_error, deterministic.mean_position_error, 1e-6);
  EXPECT_NEAR(r.max_position_error, deterministic.max_position_error, 1e-6);

  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  LocalMapper idle(&map, rig, nullptr, options);
  EXPECT_GE(idle.wait_until_mapped(0), 0.0);  // never queued: returns, nothing to wait for
}

// The wait a recording's tracker does before each keyframe (run.mapping_backlog): it returns
// only once fewer than `backlog` keyframes are pending, and the map is as good.
TEST(LocalMapperTest, RealtimeBacklogWaitBoundsThePendingKeyframes) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 3.0, 0.0, 25);
  LocalMapperOptions options;
  options.realtime = true;
  for (std::size_t backlog : {1u, 2u}) {
    const RunResult r = run_sequence(s, options, 0.02, 0.005, backlog);
    EXPECT_LT(r.max_pending_after_wait, backlog);
    EXPECT_EQ(r.stats.keyframes_processed, static_cast<int64_t>(s.keyframes.size()));
    EXPECT_LT(r.max_position_error, 0.01);
  }
  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  LocalMapper mapper(&map, rig, nullptr, options);
  EXPECT_THROW(mapper.wait_until_pending_below(0), Error);
  EXPECT_GE(mapper.wait_until_pending_below(1), 0.0);  // nothing pending: returns at once
}

TEST(LocalMapperTest, OutliersAreRemovedFromTheMap) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 3.0, 0.05, 24);
  int injected = 0;
  for (const FeatureObservation& o : s.observations) injected += o.is_outlier ? 1 : 0;
  ASSERT_GT(injected, 200);
  LocalMapperOptions options;
  options.cull_keyframes = false;
  const RunResult r = run_sequence(s, options, 0.01, 0.002);
  // Outlier pixels are random: almost none may stay linked to a map point.
  EXPECT_LT(r.outlier_links, 0.01 * injected);
  EXPECT_LT(r.outlier_links, 0.002 * r.links);
  EXPECT_LT(r.max_position_error, 0.01);
}

// RGB-D without an IMU: a mono camera with depth at every keypoint (1 % noise); depth rows in BA.
TEST(LocalMapperTest, RgbdKeepsKeyframesWithinACentimetre) {
  FeatureScenario s = make_scenario(make_mono_pinhole_rig(), 3.0, 0.0, 26);
  auto rig = std::make_shared<Rig>(s.rig);
  Map map;
  map.set_rig(rig);
  LocalMapperOptions options;
  options.use_imu = false;
  options.cull_keyframes = false;
  LocalMapper mapper(&map, rig, nullptr, options);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.01);
  double max_error = 0.0;
  for (int k = 0; k < static_cast<int>(s.keyframes.size()); ++k) {
    test::FrameOptions fo;
    fo.with_imu = false;
    fo.position_noise = k == 0 ? 0.0 : 0.02;
    fo.rotation_noise = k == 0 ? 0.0 : 0.005;
    Frame f = test::make_frame(s, k, nullptr, fo);
    const SE3 T_c_w = (s.keyframes[static_cast<std::size_t>(k)].T_w_b * s.rig.T_b_c(0)).inverse();
    for (std::size_t i = 0; i < f.cameras[0].size(); ++i) {
      const int landmark = static_cast<int>(f.cameras[0].track_ids[i] % 10'000'000);
      const double z = (T_c_w * s.landmarks_w[static_cast<std::size_t>(landmark)]).z();
      f.cameras[0].depth[i] = static_cast<float>(z * (1.0 + n(rng)));
    }
    test::attach_known_points(map, &f);
    if (k == 0) {
      std::unique_ptr<KeyFrame> kf = mapper.builder().build(f);
      kf->fixed = true;
      mapper.process_keyframe(map.add_keyframe(std::move(kf)));
    } else {
      mapper.insert_keyframe(f);
    }
  }
  EXPECT_TRUE(mapper.metric());
  for (KeyFrameId id : map.keyframe_ids()) {
    const KeyFrame& kf = *map.keyframe(id);
    std::size_t k = 0;
    while (s.keyframes[k].t_ns != kf.t_ns) ++k;
    max_error = std::max(max_error, (kf.T_w_b.translation() - s.keyframes[k].T_w_b.translation()).norm());
  }
  std::printf("RGB-D: %zu keyframes, %zu points, max position error %.4f m\n", map.num_keyframes(), map.num_points(), max_error);
  EXPECT_LT(max_error, 0.01);
  EXPECT_GT(mapper.stats().total_new_points, 200);
}

// Culling of recent points: a low found ratio (the tracker could not find it where predicted),
// and, in a metric map, a cross-camera point nobody sees again within 2 keyframes.
TEST(LocalMapperTest, RecentPointsAreCulled) {
  const FeatureScenario s = make_scenario(make_stereo_pinhole_rig(), 2.0, 0.0, 27);
  auto rig = std::make_shared<Rig>(s.rig);
  test::SyntheticDescriptors descriptors(s.landmarks_w.size(), 9);
  Map map;
  map.set_rig(rig);
  LocalMapperOptions options;
  options.use_imu = false;
  options.local_ba = false;
  options.cull_keyframes = false;
  LocalMapper mapper(&map, rig, nullptr, options);
  Frame f0 = test::make_frame(s, 0, &descriptors, {});
  const KeyFrameId k0 = mapper.insert_keyframe(f0);
  const std::vector<MapPointId> first = map.point_ids();
  ASSERT_GT(first.size(), 50u);
  // Landmarks of the first half of those points vanish from later frames.
  std::set<int> hidden;
  for (std::size_t i = 0; i < first.size() / 2; ++i) hidden.insert(test::landmark_of(map, *map.point(first[i])));
  // One visible point the tracker reports as rarely found.
  const MapPointId rare = first.back();
  map.point(rare)->visible = 10;
  map.point(rare)->found = 2;
  for (int k = 1; k <= 3; ++k) {
    Frame f = test::make_frame(s, k, &descriptors, {});
    for (FrameCamera& cam : f.cameras) {
      for (std::size_t i = 0; i < cam.size(); ++i) {
        if (hidden.count(static_cast<int>(cam.track_ids[i] % 10'000'000)) != 0) cam.track_ids[i] = -5 - static_cast<int64_t>(i);
      }
    }
    test::attach_known_points(map, &f);
    mapper.insert_keyframe(f);
  }
  (void)k0;
  int culled_hidden = 0, kept_visible = 0;
  for (std::size_t i = 0; i < first.size(); ++i) {
    const bool bad = map.point(first[i])->bad;
    if (i < first.size() / 2) culled_hidden += bad ? 1 : 0;
    else if (first[i] != rare) kept_visible += bad ? 0 : 1;
  }
  EXPECT_EQ(culled_hidden, static_cast<int>(first.size() / 2));
  EXPECT_GT(kept_visible, 0.9 * static_cast<double>(first.size() - first.size() / 2 - 1));
  EXPECT_TRUE(map.point(rare)->bad);
}

}  // namespace
}  // namespace geoflow
