// move_map_contents: keyframes and points of one map join another with fresh ids, their links,
// keyframe chain and IMU edges intact, the first moved keyframe without an edge across the gap.
#include "map/map_transfer.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace geoflow {
namespace {

// Two keyframes (one camera, three keypoints each) at t0 and t0 + 1 s seeing three points,
// the second with a (dummy) pre-integration from the first; the first fixed (a map origin).
void fill_map(Map* map, int64_t t0, double x) {
  for (int k = 0; k < 2; ++k) {
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = t0 + k * 1'000'000'000;
    kf->T_w_b = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x + k, 0.0, 0.0));
    kf->fixed = k == 0;
    if (k == 1) kf->imu_from_previous = PreintegratedImu();
    kf->cameras.resize(1);
    KeyFrameCamera& c = kf->cameras[0];
    c.features.descriptors = cv::Mat::zeros(3, 32, CV_8U);
    for (int i = 0; i < 3; ++i) {
      Keypoint kp;
      kp.uv = Eigen::Vector2f(20.0f * static_cast<float>(i + 1), 10.0f);
      c.features.keypoints.push_back(kp);
    }
    c.resize_associations();
    map->add_keyframe(std::move(kf));
  }
  const std::vector<KeyFrameId> ids = map->keyframe_ids();
  for (int i = 0; i < 3; ++i) {
    auto p = std::make_unique<MapPoint>();
    p->P_w = Eigen::Vector3d(x + i, 2.0, 1.0);
    p->observations = {{ids[0], 0, i}, {ids[1], 0, i}};
    map->add_point(std::move(p));
  }
}

TEST(MapTransfer, MovesKeyframesAndPointsWithFreshIdsAndTheirLinks) {
  Map into, from;
  fill_map(&into, 1'000'000'000, 0.0);
  fill_map(&from, 10'000'000'000, 5.0);
  const MapIdRemap ids = move_map_contents(&from, &into);
  EXPECT_EQ(from.num_keyframes(), 0u);
  EXPECT_EQ(from.num_points(), 0u);
  ASSERT_EQ(into.num_keyframes(), 4u);
  ASSERT_EQ(into.num_points(), 6u);
  ASSERT_EQ(ids.keyframes.size(), 2u);
  ASSERT_EQ(ids.points.size(), 3u);
  // Fresh ids after the receiving map's, chained after its newest keyframe in time.
  const KeyFrame* first = into.keyframe(ids.keyframe(0));
  const KeyFrame* second = into.keyframe(ids.keyframe(1));
  ASSERT_NE(first, nullptr);
  ASSERT_NE(second, nullptr);
  EXPECT_EQ(ids.keyframe(0), 2);
  EXPECT_EQ(first->previous, 1);
  EXPECT_EQ(first->next, ids.keyframe(1));
  EXPECT_EQ(first->T_w_b.translation().x(), 5.0);
  // Nothing measured the gap: no IMU edge into the first moved keyframe; the one after keeps its.
  EXPECT_FALSE(first->imu_from_previous.has_value());
  EXPECT_TRUE(second->imu_from_previous.has_value());
  EXPECT_FALSE(first->fixed);
  // Links renamed in both directions.
  for (int i = 0; i < 3; ++i) {
    const MapPointId pid = ids.point(i);
    ASSERT_NE(pid, kNoMapPoint);
    const MapPoint* p = into.point(pid);
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(p->P_w.x(), 5.0 + i);
    ASSERT_EQ(p->observations.size(), 2u);
    EXPECT_EQ(p->observations[0].keyframe, ids.keyframe(0));
    EXPECT_EQ(first->cameras[0].point_ids[static_cast<std::size_t>(i)], pid);
    EXPECT_EQ(second->cameras[0].point_ids[static_cast<std::size_t>(i)], pid);
  }
  EXPECT_EQ(ids.point(99), kNoMapPoint);
  EXPECT_EQ(ids.keyframe(99), kNoKeyFrame);
}

// A second session's clock may be behind the first's: its keyframes still join after the
// receiving map's newest (by id), their own chain intact.
TEST(MapTransfer, MovesKeyframesOfAnEarlierClockToo) {
  Map into, from;
  fill_map(&into, 10'000'000'000, 0.0);
  fill_map(&from, 1'000'000'000, 5.0);
  const MapIdRemap ids = move_map_contents(&from, &into);
  ASSERT_EQ(into.num_keyframes(), 4u);
  EXPECT_EQ(into.keyframe(ids.keyframe(0))->previous, 1);
  EXPECT_EQ(into.keyframe(ids.keyframe(1))->previous, ids.keyframe(0));
  EXPECT_TRUE(into.keyframe(ids.keyframe(1))->imu_from_previous.has_value());
  EXPECT_THROW(move_map_contents(&into, &into), Error);
}

}  // namespace
}  // namespace geoflow
