// Frame poses follow their reference keyframes after refinement, through IMU-initialisation
// events (rotation and scale) and culled keyframes, and a tied map continues the trajectory.
#include <gtest/gtest.h>

#include <memory>

#include "geometry/se3.h"
#include "geometry/so3.h"
#include "map/map.h"
#include "system/frame_record.h"

namespace geoflow {
namespace {

SE3 pose(double yaw, double x, double y, double z) {
  return SE3(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(x, y, z));
}

void expect_near(const SE3& a, const SE3& b, double tol = 1e-9) {
  EXPECT_LT((a.translation() - b.translation()).norm(), tol) << a.translation().transpose() << " vs "
                                                              << b.translation().transpose();
  EXPECT_LT(a.quaternion().angularDistance(b.quaternion()), tol);
}

KeyFrameId add_keyframe(Map* map, int64_t t_ns, const SE3& T_w_b) {
  auto kf = std::make_unique<KeyFrame>();
  kf->t_ns = t_ns;
  kf->T_w_b = T_w_b;
  return map->add_keyframe(std::move(kf));
}

FrameRecord record(std::size_t index, const SE3& T_w_b, KeyFrameId ref, const SE3& T_w_ref, std::size_t generation = 0) {
  FrameRecord r;
  r.index = index;
  r.t_ns = static_cast<int64_t>(index) * 50'000'000;
  r.has_pose = true;
  r.T_w_b = T_w_b;
  r.reference = ref;
  r.T_ref_b = T_w_ref.inverse() * T_w_b;
  r.imu_generation = generation;
  return r;
}

TEST(RefineFramePoses, FramesFollowTheirKeyframe) {
  Map map;
  const SE3 kf_pose = pose(0.1, 1.0, 0.0, 0.0);
  const KeyFrameId kf = add_keyframe(&map, 0, kf_pose);
  const SE3 tracked = pose(0.2, 1.5, 0.1, 0.0);
  std::vector<FrameRecord> records = {record(0, kf_pose, kf, kf_pose), record(1, tracked, kf, kf_pose)};
  // Local BA moves the keyframe afterwards.
  const SE3 moved = pose(0.15, 1.1, -0.05, 0.02);
  map.keyframe(kf)->T_w_b = moved;
  std::vector<MapFrameOfReference> maps(1);
  maps[0].map = &map;
  const Trajectory t = refine_frame_poses(records, maps, SE3());
  ASSERT_EQ(t.size(), 2u);
  expect_near(t[0].T_w_b, moved);
  expect_near(t[1].T_w_b, moved * kf_pose.inverse() * tracked);
  EXPECT_EQ(t[1].t_ns, 50'000'000);
}

TEST(RefineFramePoses, ScaleOfALaterImuInitialisationAppliesToTheRelativePose) {
  Map map;
  const SE3 T_b_c0 = pose(0.3, 0.05, 0.02, 0.0);  // a lever arm, so camera and body scale differ
  const SE3 kf_pose = pose(0.0, 0.0, 0.0, 0.0);
  const KeyFrameId kf = add_keyframe(&map, 0, kf_pose);
  const SE3 tracked = pose(0.1, 0.4, 0.2, 0.1);
  std::vector<FrameRecord> records = {record(1, tracked, kf, kf_pose, 0)};
  // The IMU initialisation scales and rotates the map (p -> s R p for camera-0 centres).
  ImuInitializationEvent e;
  e.generation = 1;
  e.scale = 2.0;
  e.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  e.T_b_c0 = T_b_c0;
  map.keyframe(kf)->T_w_b = e.transform_pose(kf_pose);
  std::vector<MapFrameOfReference> maps(1);
  maps[0].map = &map;
  maps[0].imu_events = {e};
  const Trajectory t = refine_frame_poses(records, maps, T_b_c0);
  ASSERT_EQ(t.size(), 1u);
  // Exactly the tracked pose carried through the same transformation.
  expect_near(t[0].T_w_b, e.transform_pose(tracked));
  // A frame tracked after the event is not scaled again.
  records = {record(1, e.transform_pose(tracked), kf, map.keyframe(kf)->T_w_b, 1)};
  expect_near(refine_frame_poses(records, maps, T_b_c0)[0].T_w_b, e.transform_pose(tracked));
}

TEST(RefineFramePoses, FramesOfACulledKeyframeFollowItsParent) {
  Map map;
  const SE3 a = pose(0.0, 0.0, 0.0, 0.0), b = pose(0.1, 1.0, 0.0, 0.0), c = pose(0.0, 2.0, 0.0, 0.0);
  const KeyFrameId ka = add_keyframe(&map, 0, a);
  const KeyFrameId kb = add_keyframe(&map, 50'000'000, b);
  const KeyFrameId kc = add_keyframe(&map, 100'000'000, c);
  const SE3 between = pose(0.05, 1.5, 0.1, 0.0);
  std::vector<FrameRecord> records = {record(0, a, ka, a), record(1, b, kb, b), record(2, between, kb, b)};
  // kb is culled, then a correction moves the rest of the map (ka, kc) by a known motion.
  ASSERT_TRUE(map.erase_keyframe(kb));
  const SE3 shift = pose(0.2, 0.0, 0.5, 0.0);
  map.keyframe(ka)->T_w_b = shift * a;
  map.keyframe(kc)->T_w_b = shift * c;
  std::vector<MapFrameOfReference> maps(1);
  maps[0].map = &map;
  const Trajectory t = refine_frame_poses(records, maps, SE3());
  ASSERT_EQ(t.size(), 3u);
  expect_near(t[1].T_w_b, shift * b);  // where kb stands beside ka
  expect_near(t[2].T_w_b, shift * between);
}

TEST(RefineFramePoses, FramesWithoutKeyframeTakeTheCorrectionOfTheirWorldRevision) {
  // Frames 1 and 2 lost their keyframe link; a loop correction (world revision 1) moved the map
  // by `shift` between them: frame 1 was tracked in the old frame, frame 2 in the corrected one.
  Map map;
  const SE3 a = pose(0.0, 0.0, 0.0, 0.0), c = pose(0.0, 3.0, 0.0, 0.0);
  const SE3 shift = pose(0.3, 0.4, -0.2, 0.0);
  const KeyFrameId ka = add_keyframe(&map, 0, shift * a);
  const KeyFrameId kc = add_keyframe(&map, 150'000'000, c);
  const SE3 f1 = pose(0.0, 1.0, 0.0, 0.0), f2 = pose(0.0, 2.0, 0.0, 0.0);
  std::vector<FrameRecord> records = {record(0, a, ka, a), record(1, f1, kNoKeyFrame, SE3()),
                                      record(2, shift * f2, kNoKeyFrame, SE3()), record(3, c, kc, c)};
  records[2].world_revision = records[3].world_revision = 1;
  std::vector<MapFrameOfReference> maps(1);
  maps[0].map = &map;
  const Trajectory t = refine_frame_poses(records, maps, SE3());
  ASSERT_EQ(t.size(), 4u);
  expect_near(t[1].T_w_b, shift * f1);  // frame 0's correction (same revision, earlier)
  expect_near(t[2].T_w_b, shift * f2);  // frame 3's (same revision, later): none more
}

TEST(RefineFramePoses, TiedMapContinuesTheTrajectory) {
  Map first, second;
  const SE3 a = pose(0.0, 3.0, 1.0, 0.0);
  const KeyFrameId ka = add_keyframe(&first, 0, a);
  // The second map starts at its own origin; its first frame is tied to output pose `tie`.
  const KeyFrameId kb = add_keyframe(&second, 0, SE3());
  const SE3 later = pose(0.2, 0.3, 0.0, 0.0);
  std::vector<FrameRecord> records = {record(0, a, ka, a), record(5, SE3(), kb, SE3()), record(6, later, kb, SE3())};
  records[1].map_index = records[2].map_index = 1;
  const SE3 tie = pose(0.5, 3.5, 1.2, 0.0);
  std::vector<MapFrameOfReference> maps(2);
  maps[0].map = &first;
  maps[1].map = &second;
  maps[1].tied = true;
  maps[1].tie_record = 1;
  maps[1].tie_pose = tie;
  // The second map is re-oriented after the tie (its IMU initialisation): the tie still holds.
  const SE3 rotate = pose(1.0, 0.0, 0.0, 0.0);
  second.keyframe(kb)->T_w_b = rotate;
  const Trajectory t = refine_frame_poses(records, maps, SE3());
  ASSERT_EQ(t.size(), 3u);
  expect_near(t[0].T_w_b, a);
  expect_near(t[1].T_w_b, tie);
  expect_near(t[2].T_w_b, tie * later);
}

TEST(RefineFramePoses, FramesWithoutPoseAreLeftOut) {
  Map map;
  std::vector<FrameRecord> records(3);
  for (std::size_t i = 0; i < 3; ++i) {
    records[i].index = i;
    records[i].t_ns = static_cast<int64_t>(i);
  }
  records[1].has_pose = true;  // no reference keyframe: the tracked pose stands
  records[1].T_w_b = pose(0.0, 1.0, 2.0, 3.0);
  std::vector<MapFrameOfReference> maps(1);
  maps[0].map = &map;
  const Trajectory t = refine_frame_poses(records, maps, SE3());
  ASSERT_EQ(t.size(), 1u);
  expect_near(t[0].T_w_b, records[1].T_w_b);
}

}  // namespace
}  // namespace geoflow
