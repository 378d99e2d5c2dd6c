#include "mapping/keyframe_builder.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "features/feature_test_images.h"
#include "features/matcher.h"
#include "features/orb/orb_frontend.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

// A frame of the mono rig with tracked keypoints taken from an ORB extraction (as if tracked),
// some with map points, one outlier, depth on some.
Frame make_tracked_frame(const OrbFrontend& orb, const cv::Mat& image, int tracked) {
  FeatureSet fs;
  orb.extract(image, cv::Mat(), &fs);
  Frame f;
  f.t_ns = 123;
  f.T_w_b = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 3));
  f.v_w = Eigen::Vector3d(0.5, 0, 0);
  PreintegratedImu pre{ImuBias(), ImuNoise()};
  pre.integrate(0.01, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81));
  f.imu_from_keyframe = pre;
  f.cameras.resize(1);
  FrameCamera& cam = f.cameras[0];
  cam.image = image;
  for (int i = 0; i < tracked; ++i) {
    Keypoint kp = fs.keypoints[static_cast<std::size_t>(i)];
    kp.angle = -1.0f;  // optical flow does not know it
    cam.keypoints.push_back(kp);
    cam.track_ids.push_back(1000 + i);
    cam.point_ids.push_back(i < 10 ? i : kNoMapPoint);
    cam.inlier.push_back(i != 3);
    cam.depth.push_back(i % 2 == 0 ? 2.5f : 0.0f);
  }
  return f;
}

TEST(KeyFrameBuilderTest, TrackedKeypointsKeepTheirIndicesAndGetDescriptors) {
  const cv::Mat image = test::make_textured_image(752, 480, 5);
  auto rig = std::make_shared<Rig>(make_mono_pinhole_rig());
  OrbFrontend orb;
  const Frame f = make_tracked_frame(orb, image, 60);
  KeyFrameBuilderOptions options;
  KeyFrameBuilder builder(rig, &orb, options);
  const std::unique_ptr<KeyFrame> kf = builder.build(f);
  ASSERT_EQ(kf->cameras.size(), 1u);
  const KeyFrameCamera& cam = kf->cameras[0];
  EXPECT_EQ(kf->t_ns, 123);
  EXPECT_TRUE(kf->imu_from_previous.has_value());
  EXPECT_EQ(kf->v_w, f.v_w);
  // Tracked first, in order; then fresh detections away from them.
  ASSERT_GT(cam.size(), 200u);
  ASSERT_EQ(cam.features.descriptors.rows, static_cast<int>(cam.size()));
  EXPECT_EQ(cam.point_ids.size(), cam.size());
  EXPECT_EQ(cam.depth.size(), cam.size());
  EXPECT_EQ(cam.track_ids.size(), cam.size());
  for (int i = 0; i < 60; ++i) {
    EXPECT_EQ(cam.features.keypoints[static_cast<std::size_t>(i)].uv, f.cameras[0].keypoints[static_cast<std::size_t>(i)].uv);
    EXPECT_GE(cam.features.keypoints[static_cast<std::size_t>(i)].angle, 0.0f);
    EXPECT_EQ(cam.track_ids[static_cast<std::size_t>(i)], 1000 + i);
    EXPECT_EQ(cam.depth[static_cast<std::size_t>(i)], i % 2 == 0 ? 2.5f : 0.0f);
  }
  EXPECT_EQ(cam.point_ids[2], 2);
  EXPECT_EQ(cam.point_ids[3], kNoMapPoint);  // the outlier loses its map point
  EXPECT_EQ(cam.point_ids[20], kNoMapPoint);
  for (std::size_t i = 60; i < cam.size(); ++i) {
    EXPECT_EQ(cam.track_ids[i], -1);
    EXPECT_EQ(cam.point_ids[i], kNoMapPoint);
    for (int j = 0; j < 60; ++j) {
      EXPECT_GT((cam.features.keypoints[i].uv - cam.features.keypoints[static_cast<std::size_t>(j)].uv).norm(),
                options.new_feature_min_distance_px - 1.5f);
    }
  }
  // Described tracked keypoints carry the extractor's descriptors.
  FeatureSet fs;
  orb.extract(image, cv::Mat(), &fs);
  int same = 0;
  for (int i = 0; i < 60; ++i) {
    same += hamming_distance(cam.features.descriptors.ptr<uint8_t>(i), fs.descriptors.ptr<uint8_t>(i), 32) == 0;
  }
  EXPECT_EQ(same, 60);
}

TEST(KeyFrameBuilderTest, GivenDescriptorsAreUsedAndWithoutImagesNothingIsDetected) {
  auto rig = std::make_shared<Rig>(make_mono_pinhole_rig());
  Frame f;
  f.cameras.resize(1);
  for (int i = 0; i < 5; ++i) {
    Keypoint kp;
    kp.uv = Eigen::Vector2f(50.0f + 20.0f * static_cast<float>(i), 60.0f);
    f.cameras[0].keypoints.push_back(kp);
  }
  f.cameras[0].descriptors = cv::Mat(5, 32, CV_8U, cv::Scalar(7));
  OrbFrontend orb;
  KeyFrameBuilder builder(rig, &orb);
  const std::unique_ptr<KeyFrame> kf = builder.build(f);
  EXPECT_EQ(kf->cameras[0].size(), 5u);
  EXPECT_EQ(kf->cameras[0].features.descriptors.at<uint8_t>(4, 31), 7);
  EXPECT_EQ(kf->cameras[0].track_ids, std::vector<int64_t>(5, -1));

  Map map;
  const KeyFrameId id = builder.insert(f, &map);
  EXPECT_EQ(map.keyframe(id)->cameras[0].size(), 5u);

  Frame wrong = f;
  wrong.cameras[0].track_ids = {1, 2};
  EXPECT_THROW(builder.build(wrong), Error);
  Frame two = f;
  two.cameras.resize(2);
  EXPECT_THROW(builder.build(two), Error);
}

TEST(KeyFrameBuilderTest, InsertLinksTheTrackedMapPoints) {
  auto rig = std::make_shared<Rig>(make_mono_pinhole_rig());
  Map map;
  auto p = std::make_unique<MapPoint>();
  p->P_w = Eigen::Vector3d(0, 0, 3);
  const MapPointId pid = map.add_point(std::move(p));
  Frame f;
  f.cameras.resize(1);
  Keypoint kp;
  f.cameras[0].keypoints = {kp, kp};
  f.cameras[0].point_ids = {kNoMapPoint, pid};
  KeyFrameBuilder builder(rig, nullptr);
  const KeyFrameId id = builder.insert(f, &map);
  ASSERT_EQ(map.point(pid)->observations.size(), 1u);
  EXPECT_EQ(map.point(pid)->observations[0], (PointObservation{id, 0, 1}));
}

}  // namespace
}  // namespace geoflow
