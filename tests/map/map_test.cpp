#include "map/map.h"

#include <gtest/gtest.h>

#include <random>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "features/matcher.h"

namespace geoflow {
namespace {

// A keyframe with `cameras` cameras of `keypoints` keypoints each, random 256-bit descriptors.
std::unique_ptr<KeyFrame> make_keyframe(int64_t t_ns, int cameras, int keypoints, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  auto kf = std::make_unique<KeyFrame>();
  kf->t_ns = t_ns;
  kf->T_w_b = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * static_cast<double>(t_ns) * 1e-9, 0, 0));
  kf->cameras.resize(static_cast<std::size_t>(cameras));
  for (KeyFrameCamera& cam : kf->cameras) {
    cam.features.levels = 8;
    cam.features.scale_factor = 1.2f;
    cam.features.descriptors.create(keypoints, 32, CV_8U);
    for (int i = 0; i < keypoints; ++i) {
      Keypoint kp;
      kp.uv = Eigen::Vector2f(10.0f * static_cast<float>(i), 5.0f);
      kp.octave = i % 3;
      kp.scale = std::pow(1.2f, static_cast<float>(kp.octave));
      cam.features.keypoints.push_back(kp);
      for (int b = 0; b < 32; ++b) cam.features.descriptors.at<uint8_t>(i, b) = static_cast<uint8_t>(byte(rng));
    }
    cam.resize_associations();
  }
  return kf;
}

MapPointId add_point_at(Map* map, const Eigen::Vector3d& P) {
  auto p = std::make_unique<MapPoint>();
  p->P_w = P;
  return map->add_point(std::move(p));
}

// Every link is present in both directions.
void expect_consistent(const Map& map) {
  for (const auto& [pid, p] : map.all_points()) {
    for (const PointObservation& o : p->observations) {
      const KeyFrame* kf = map.keyframe(o.keyframe);
      ASSERT_NE(kf, nullptr);
      EXPECT_FALSE(kf->bad);
      EXPECT_EQ(kf->cameras[static_cast<std::size_t>(o.camera)].point_ids[static_cast<std::size_t>(o.keypoint)], pid);
    }
  }
  for (const auto& [kid, kf] : map.all_keyframes()) {
    for (int c = 0; c < static_cast<int>(kf->cameras.size()); ++c) {
      const KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(c)];
      for (int i = 0; i < static_cast<int>(cam.point_ids.size()); ++i) {
        const MapPointId pid = cam.point_ids[static_cast<std::size_t>(i)];
        if (pid == kNoMapPoint) continue;
        const MapPoint* p = map.point(pid);
        ASSERT_NE(p, nullptr);
        EXPECT_FALSE(p->bad);
        const PointObservation o{kid, c, i};
        EXPECT_NE(std::find(p->observations.begin(), p->observations.end(), o), p->observations.end());
      }
    }
  }
}

TEST(MapTest, IdsAreFreshAndInTimeOrderAndChained) {
  Map map;
  EXPECT_EQ(map.newest_keyframe(), kNoKeyFrame);
  auto kf = make_keyframe(0, 1, 4, 1);
  kf->id = 77;  // ignored
  const KeyFrameId a = map.add_keyframe(std::move(kf));
  const KeyFrameId b = map.add_keyframe(make_keyframe(100, 1, 4, 2));
  const KeyFrameId c = map.add_keyframe(make_keyframe(200, 1, 4, 3));
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, 1);
  EXPECT_EQ(c, 2);
  EXPECT_EQ(map.keyframe(a)->previous, kNoKeyFrame);
  EXPECT_EQ(map.keyframe(a)->next, b);
  EXPECT_EQ(map.keyframe(b)->previous, a);
  EXPECT_EQ(map.keyframe(b)->next, c);
  EXPECT_EQ(map.newest_keyframe(), c);
  EXPECT_EQ(map.oldest_keyframe(), a);
  EXPECT_EQ(map.keyframe_ids(), (std::vector<KeyFrameId>{0, 1, 2}));
  EXPECT_EQ(map.keyframe(99), nullptr);

  std::vector<MapPointId> pids;
  for (int i = 0; i < 5; ++i) pids.push_back(add_point_at(&map, Eigen::Vector3d(i, 0, 3)));
  EXPECT_EQ(pids, (std::vector<MapPointId>{0, 1, 2, 3, 4}));
  map.add_observation(1, a, 0, 0);
  map.erase_point(1);
  EXPECT_EQ(add_point_at(&map, Eigen::Vector3d::Zero()), 5);  // never reused
  EXPECT_EQ(map.point_ids(), (std::vector<MapPointId>{0, 2, 3, 4, 5}));
  EXPECT_EQ(map.num_points(), 5u);
  EXPECT_EQ(map.num_keyframes(), 3u);
}

TEST(MapTest, ObservationsAreLinkedBothWays) {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(0, 2, 5, 1));
  const KeyFrameId b = map.add_keyframe(make_keyframe(100, 2, 5, 2));
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(0, 0, 4));
  const MapPointId q = add_point_at(&map, Eigen::Vector3d(1, 0, 4));
  map.add_observation(p, a, 0, 1);
  map.add_observation(p, a, 1, 3);
  map.add_observation(p, b, 0, 2);
  EXPECT_EQ(map.point(p)->observations.size(), 3u);
  EXPECT_EQ(map.keyframe(a)->cameras[1].point_ids[3], p);
  EXPECT_EQ(map.keyframe(a)->num_associated(), 2);
  EXPECT_EQ(map.point(p)->first_keyframe, a);
  expect_consistent(map);

  // Re-associating a keypoint moves it from p to q.
  map.add_observation(q, b, 0, 2);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[2], q);
  EXPECT_EQ(map.point(p)->observations.size(), 2u);
  // A second keypoint of the same camera takes the point over from the first one.
  map.add_observation(q, b, 0, 4);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[2], kNoMapPoint);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[4], q);
  EXPECT_EQ(map.point(q)->observations.size(), 1u);
  expect_consistent(map);

  map.erase_observation(p, a, 1, 3);
  EXPECT_EQ(map.keyframe(a)->cameras[1].point_ids[3], kNoMapPoint);
  EXPECT_EQ(map.point(p)->observations.size(), 1u);
  map.erase_observation(p, a, 0, 1);
  EXPECT_TRUE(map.point(p)->bad);  // no observation left
  expect_consistent(map);

  EXPECT_THROW(map.add_observation(q, a, 2, 0), Error);
  EXPECT_THROW(map.add_observation(q, a, 0, 5), Error);
  EXPECT_THROW(map.add_observation(42, a, 0, 0), Error);
  EXPECT_THROW(map.add_observation(p, a, 0, 0), Error);  // bad point
}

TEST(MapTest, AddKeyframeAndAddPointLinkGivenAssociations) {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(0, 1, 4, 1));
  auto point = std::make_unique<MapPoint>();
  point->P_w = Eigen::Vector3d(0, 0, 2);
  point->observations.push_back({a, 0, 2});
  const MapPointId p = map.add_point(std::move(point));
  EXPECT_EQ(map.keyframe(a)->cameras[0].point_ids[2], p);
  const MapPointId dead = add_point_at(&map, Eigen::Vector3d(0, 1, 2));
  map.erase_point(dead);

  auto kf = make_keyframe(100, 1, 4, 2);
  kf->cameras[0].point_ids[1] = p;
  kf->cameras[0].point_ids[3] = dead;
  const KeyFrameId b = map.add_keyframe(std::move(kf));
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[1], p);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[3], kNoMapPoint);
  EXPECT_EQ(map.point(p)->observations.size(), 2u);
  expect_consistent(map);

  auto broken = make_keyframe(200, 1, 4, 3);
  broken->cameras[0].point_ids[0] = 1234;
  EXPECT_THROW(map.add_keyframe(std::move(broken)), Error);
}

TEST(MapTest, ErasePointUnlinksEverything) {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(0, 1, 4, 1));
  const KeyFrameId b = map.add_keyframe(make_keyframe(100, 1, 4, 2));
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(0, 0, 3));
  map.add_observation(p, a, 0, 0);
  map.add_observation(p, b, 0, 3);
  map.erase_point(p);
  EXPECT_TRUE(map.point(p)->bad);
  EXPECT_TRUE(map.point(p)->observations.empty());
  EXPECT_EQ(map.keyframe(a)->cameras[0].point_ids[0], kNoMapPoint);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[3], kNoMapPoint);
  EXPECT_TRUE(map.points_seen_by({a, b}).empty());
  EXPECT_EQ(map.num_points(), 0u);
}

// Constant-rate samples with a smoothly varying gyro and accel over [t0, t1].
ImuSamples imu_samples(int64_t t0, int64_t t1) {
  ImuSamples s;
  for (int64_t t = t0; t <= t1; t += 5'000'000) {
    const double ts = static_cast<double>(t) * 1e-9;
    ImuSample x;
    x.t_ns = t;
    x.gyro = Eigen::Vector3d(0.3 * std::sin(ts), 0.2, -0.1 * std::cos(2 * ts));
    x.accel = Eigen::Vector3d(0.5 * std::cos(ts), 0.1, 9.81 + 0.2 * std::sin(3 * ts));
    s.push_back(x);
  }
  return s;
}

TEST(MapTest, EraseKeyframeRelinksAndMergesImu) {
  Map map;
  const int64_t t[4] = {0, 200'000'000, 450'000'000, 700'000'000};
  const ImuSamples samples = imu_samples(0, t[3]);
  KeyFrameId ids[4];
  for (int k = 0; k < 4; ++k) {
    auto kf = make_keyframe(t[k], 1, 6, static_cast<uint64_t>(k + 1));
    if (k > 0) {
      PreintegratedImu pre{ImuBias(), ImuNoise()};
      pre.add_samples(samples, t[k - 1], t[k]);
      kf->imu_from_previous = pre;
    }
    ids[k] = map.add_keyframe(std::move(kf));
  }
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(0, 0, 3));
  map.add_observation(p, ids[1], 0, 2);
  map.add_observation(p, ids[2], 0, 2);
  map.add_observation(p, ids[3], 0, 2);

  EXPECT_FALSE(map.erase_keyframe(ids[0]));  // first
  EXPECT_FALSE(map.erase_keyframe(ids[3]));  // newest
  ASSERT_TRUE(map.erase_keyframe(ids[1]));
  EXPECT_FALSE(map.erase_keyframe(ids[1]));  // already bad
  EXPECT_TRUE(map.keyframe(ids[1])->bad);
  EXPECT_EQ(map.keyframe(ids[0])->next, ids[2]);
  EXPECT_EQ(map.keyframe(ids[2])->previous, ids[0]);
  EXPECT_EQ(map.keyframe_ids(), (std::vector<KeyFrameId>{ids[0], ids[2], ids[3]}));
  EXPECT_EQ(map.point(p)->observations.size(), 2u);
  expect_consistent(map);
  // The culled keyframe keeps one empty camera per rig camera and nothing else of weight.
  const KeyFrame& culled = *map.keyframe(ids[1]);
  ASSERT_EQ(culled.cameras.size(), 1u);
  EXPECT_EQ(culled.cameras[0].size(), 0u);
  EXPECT_TRUE(culled.cameras[0].features.descriptors.empty());
  EXPECT_TRUE(culled.cameras[0].point_ids.empty());
  EXPECT_TRUE(culled.unified_descriptor.empty());
  EXPECT_FALSE(culled.imu_from_previous.has_value());

  // keyframe 2's pre-integration now spans keyframe 0 -> 2, as one integration over it does.
  PreintegratedImu direct{ImuBias(), ImuNoise()};
  direct.add_samples(samples, t[0], t[2]);
  const PreintegratedImu& merged = *map.keyframe(ids[2])->imu_from_previous;
  EXPECT_NEAR(merged.dt(), 0.45, 1e-12);
  EXPECT_LT((merged.delta_R() - direct.delta_R()).norm(), 1e-9);
  EXPECT_LT((merged.delta_v() - direct.delta_v()).norm(), 1e-9);
  EXPECT_LT((merged.delta_p() - direct.delta_p()).norm(), 1e-9);
  EXPECT_LT((merged.covariance() - direct.covariance()).norm(), 1e-9 * direct.covariance().norm());
  ASSERT_TRUE(merged.t_start_ns().has_value());
  EXPECT_EQ(*merged.t_start_ns(), t[0]);

  // A fixed keyframe stays.
  map.keyframe(ids[2])->fixed = true;
  EXPECT_FALSE(map.erase_keyframe(ids[2]));
}

TEST(MapTest, CulledKeyframesFollowTheirParentChain) {
  Map map;
  KeyFrameId ids[4];
  for (int k = 0; k < 4; ++k) {
    auto kf = make_keyframe(100'000'000LL * k, 1, 4, static_cast<uint64_t>(k + 1));
    kf->T_w_b = SE3(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                    Eigen::Vector3d(1.0 * k, 0.2 * k, 0.0));
    ids[k] = map.add_keyframe(std::move(kf));
  }
  const SE3 T1 = map.keyframe(ids[1])->T_w_b, T2 = map.keyframe(ids[2])->T_w_b;
  // 1 is culled beside 0; then 2 beside 0 (its previous by then): a chain 2 -> 0 and 1 -> 0.
  ASSERT_TRUE(map.erase_keyframe(ids[1]));
  ASSERT_TRUE(map.erase_keyframe(ids[2]));
  EXPECT_EQ(map.keyframe(ids[1])->culled_parent, ids[0]);
  EXPECT_EQ(map.keyframe(ids[2])->culled_parent, ids[0]);
  // A correction moves keyframe 0: the culled ones move with it, rigidly.
  const SE3 C(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d(0, 1, 2));
  map.keyframe(ids[0])->T_w_b = C * map.keyframe(ids[0])->T_w_b;
  SE3 followed;
  ASSERT_TRUE(map.followed_pose(ids[1], &followed));
  EXPECT_LT((followed.matrix() - (C * T1).matrix()).norm(), 1e-9);
  ASSERT_TRUE(map.followed_pose(ids[2], &followed));
  EXPECT_LT((followed.matrix() - (C * T2).matrix()).norm(), 1e-9);
  ASSERT_TRUE(map.followed_pose(ids[3], &followed));  // good: its own pose
  EXPECT_LT((followed.matrix() - map.keyframe(ids[3])->T_w_b.matrix()).norm(), 1e-12);
  EXPECT_FALSE(map.followed_pose(99, &followed));
}

TEST(MapTest, ReplacePointMovesObservationsAndCounters) {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(0, 1, 4, 1));
  const KeyFrameId b = map.add_keyframe(make_keyframe(100, 1, 4, 2));
  const KeyFrameId c = map.add_keyframe(make_keyframe(200, 1, 4, 3));
  const MapPointId from = add_point_at(&map, Eigen::Vector3d(0, 0, 3));
  const MapPointId into = add_point_at(&map, Eigen::Vector3d(0, 0, 3.01));
  map.add_observation(from, a, 0, 0);
  map.add_observation(from, b, 0, 1);
  map.add_observation(into, b, 0, 2);  // b already sees `into`: b keeps keypoint 2
  map.add_observation(into, c, 0, 3);
  map.point(from)->visible = 5;
  map.point(from)->found = 4;
  map.point(into)->visible = 3;
  map.point(into)->found = 2;
  map.replace_point(from, into);
  EXPECT_TRUE(map.point(from)->bad);
  const MapPoint& q = *map.point(into);
  EXPECT_EQ(q.observations.size(), 3u);
  EXPECT_EQ(map.keyframe(a)->cameras[0].point_ids[0], into);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[1], kNoMapPoint);
  EXPECT_EQ(map.keyframe(b)->cameras[0].point_ids[2], into);
  EXPECT_EQ(q.visible, 8);
  EXPECT_EQ(q.found, 6);
  expect_consistent(map);
}

TEST(MapTest, CovisibilityIsOrderedBySharedPointsThenId) {
  Map map;
  std::vector<KeyFrameId> k;
  for (int i = 0; i < 5; ++i) k.push_back(map.add_keyframe(make_keyframe(100 * i, 2, 10, static_cast<uint64_t>(i + 1))));
  // k0 shares 2 points with k1, 5 with k2, 2 with k3 (one seen in both of k3's cameras), 0 with k4.
  auto shared = [&](KeyFrameId other, int n, int offset) {
    for (int i = 0; i < n; ++i) {
      const MapPointId p = add_point_at(&map, Eigen::Vector3d(i, offset, 5));
      map.add_observation(p, k[0], 0, offset + i);
      map.add_observation(p, other, 0, i);
      if (other == k[3] && i == 0) map.add_observation(p, other, 1, 7);
    }
  };
  shared(k[1], 2, 0);
  shared(k[2], 5, 2);
  shared(k[3], 2, 7);
  const MapPointId lone = add_point_at(&map, Eigen::Vector3d(9, 9, 9));
  map.add_observation(lone, k[4], 0, 9);

  const auto covis = map.covisible_keyframes(k[0]);
  ASSERT_EQ(covis.size(), 3u);
  EXPECT_EQ(covis[0], std::make_pair(k[2], 5));
  EXPECT_EQ(covis[1], std::make_pair(k[1], 2));  // ties: lower id first
  EXPECT_EQ(covis[2], std::make_pair(k[3], 2));
  EXPECT_EQ(map.covisible_keyframes(k[0], 3).size(), 1u);
  EXPECT_TRUE(map.covisible_keyframes(k[4]).empty());
  EXPECT_EQ(map.covisible_keyframes(k[3]), (std::vector<std::pair<KeyFrameId, int>>{{k[0], 2}}));

  EXPECT_EQ(map.local_keyframes(k[0], 3), (std::vector<KeyFrameId>{k[0], k[2], k[1]}));
  EXPECT_EQ(map.local_keyframes(k[0], 10), (std::vector<KeyFrameId>{k[0], k[2], k[1], k[3]}));
  EXPECT_EQ(map.local_keyframes(k[4], 10), (std::vector<KeyFrameId>{k[4]}));
  EXPECT_TRUE(map.local_keyframes(99, 3).empty());

  const std::vector<MapPointId> seen = map.points_seen_by({k[1], k[3]});
  EXPECT_EQ(seen.size(), 4u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));

  // A culled keyframe no longer counts.
  ASSERT_TRUE(map.erase_keyframe(k[2]));
  EXPECT_EQ(map.covisible_keyframes(k[0]).front(), std::make_pair(k[1], 2));
}

TEST(MapTest, RepresentativeDescriptorHasLeastMedianHammingDistance) {
  Map map;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat base(1, 32, CV_8U);
  for (int b = 0; b < 32; ++b) base.at<uint8_t>(0, b) = static_cast<uint8_t>(byte(rng));
  // Five observations: flips of 3, 30, 8, 60, 1 bits from `base` at disjoint positions.
  const int flips[5] = {3, 30, 8, 60, 1};
  std::vector<cv::Mat> descs;
  int bit = 0;
  for (int f : flips) {
    cv::Mat d = base.clone();
    for (int i = 0; i < f; ++i, ++bit) d.at<uint8_t>(0, bit / 8) ^= static_cast<uint8_t>(1u << (bit % 8));
    descs.push_back(d);
  }
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(0, 0, 2));
  for (int k = 0; k < 5; ++k) {
    auto kf = make_keyframe(100 * k, 1, 3, static_cast<uint64_t>(k));
    descs[static_cast<std::size_t>(k)].copyTo(kf->cameras[0].features.descriptors.row(1));
    const KeyFrameId id = map.add_keyframe(std::move(kf));
    map.add_observation(p, id, 0, 1);
  }
  // Brute-force reference.
  int best = -1;
  double best_median = 1e9;
  for (int i = 0; i < 5; ++i) {
    std::vector<double> d;
    for (int j = 0; j < 5; ++j) d.push_back(descriptor_distance(DescriptorKind::kBinary256, descs[static_cast<std::size_t>(i)], descs[static_cast<std::size_t>(j)]));
    std::sort(d.begin(), d.end());
    if (d[2] < best_median) {
      best_median = d[2];
      best = i;
    }
  }
  // Disjoint flips: d(i, j) = f_i + f_j, so the observation with the fewest flips (1) wins.
  EXPECT_EQ(best, 4);
  EXPECT_EQ(cv::norm(map.point(p)->descriptor, descs[static_cast<std::size_t>(best)], cv::NORM_HAMMING), 0.0);
}

// Two keyframes of a one-pinhole rig whose camera sits 1 m above the body: camera centres
// (0, 0, 1) at keyframe a and (2, 0, 1) at keyframe b.
struct TwoViewMap {
  Map map;
  KeyFrameId a = kNoKeyFrame, b = kNoKeyFrame;
  TwoViewMap() {
    auto rig = std::make_shared<Rig>();
    rig->add_camera({"cam0", make_camera_model("pinhole-radtan", 640, 480, {400, 400, 320, 240}, {}),
                     SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1))});
    map.set_rig(rig);
    auto kf0 = make_keyframe(0, 1, 3, 1);
    kf0->T_w_b = SE3();
    auto kf1 = make_keyframe(100, 1, 3, 2);
    kf1->T_w_b = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2, 0, 0));
    a = map.add_keyframe(std::move(kf0));
    b = map.add_keyframe(std::move(kf1));
  }
};

TEST(MapTest, NormalAndDistanceRangeFollowTheViews) {
  TwoViewMap views;
  Map& map = views.map;
  const KeyFrameId a = views.a, b = views.b;
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(1, 0, 5));
  map.add_observation(p, a, 0, 2);  // octave 2
  map.add_observation(p, b, 0, 0);
  const MapPoint& q = *map.point(p);
  // Camera centres (0,0,1) and (2,0,1): the mean direction is +z.
  EXPECT_LT((q.normal_w - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  const double d = std::sqrt(1.0 + 16.0);
  EXPECT_NEAR(q.max_distance, d * 1.2 * 1.2, 1e-5);  // keypoint scales are float
  EXPECT_NEAR(q.min_distance, d * 1.2 * 1.2 / std::pow(1.2, 7), 1e-5);
}

// After bundle adjustment moves a point, the geometry-only update follows it (normal, distance
// range) and leaves the descriptor, which only the observations decide.
TEST(MapTest, GeometryUpdateFollowsAMovedPointAndKeepsTheDescriptor) {
  TwoViewMap views;
  Map& map = views.map;
  const KeyFrameId a = views.a, b = views.b;
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(1, 0, 5));
  map.add_observation(p, a, 0, 0);
  map.add_observation(p, b, 0, 0);
  const cv::Mat descriptor = map.point(p)->descriptor.clone();
  // Moved right above camera a's centre (0, 0, 1), 6 m away from it.
  map.point(p)->P_w = Eigen::Vector3d(0, 0, 7);
  map.update_point_geometry(p);
  const MapPoint& q = *map.point(p);
  const Eigen::Vector3d from_b = (Eigen::Vector3d(0, 0, 7) - Eigen::Vector3d(2, 0, 1)).normalized();
  EXPECT_LT((q.normal_w - (Eigen::Vector3d::UnitZ() + from_b).normalized()).norm(), 1e-12);
  EXPECT_NEAR(q.max_distance, 6.0, 1e-6);  // octave 0 of the creating keyframe a
  EXPECT_EQ(cv::norm(q.descriptor, descriptor, cv::NORM_HAMMING), 0.0);
  // The full update gives the same geometry.
  const Eigen::Vector3d normal = q.normal_w;
  map.update_point_statistics(p);
  EXPECT_LT((map.point(p)->normal_w - normal).norm(), 1e-15);
  EXPECT_NEAR(map.point(p)->max_distance, 6.0, 1e-6);
}

TEST(MapTest, SimilarityMovesPosesPointsAndVelocities) {
  Map map;
  auto kf = make_keyframe(0, 1, 2, 1);
  kf->T_w_b = SE3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())), Eigen::Vector3d(1, 2, 3));
  kf->v_w = Eigen::Vector3d(0.5, 0, 0);
  const KeyFrameId a = map.add_keyframe(std::move(kf));
  const MapPointId p = add_point_at(&map, Eigen::Vector3d(0, 1, 4));
  map.add_observation(p, a, 0, 0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(0.1, -0.2, 0.3);
  const double s = 2.5;
  // The point in the body frame scales by s; the body velocity rotates and scales.
  const Eigen::Vector3d p_b = map.keyframe(a)->T_w_b.inverse() * map.point(p)->P_w;
  map.apply_similarity(s, R, t);
  EXPECT_LT((map.point(p)->P_w - (s * (R * Eigen::Vector3d(0, 1, 4)) + t)).norm(), 1e-12);
  EXPECT_LT((map.keyframe(a)->T_w_b.translation() - (s * (R * Eigen::Vector3d(1, 2, 3)) + t)).norm(), 1e-12);
  EXPECT_LT((map.keyframe(a)->v_w - s * (R * Eigen::Vector3d(0.5, 0, 0))).norm(), 1e-12);
  EXPECT_LT((map.keyframe(a)->T_w_b.inverse() * map.point(p)->P_w - s * p_b).norm(), 1e-12);
  EXPECT_THROW(map.apply_similarity(0.0, R, t), Error);
}

}  // namespace
}  // namespace geoflow
