#include "sim/render.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "sim/world.h"

namespace geoflow {
namespace {

// Camera z = body x (forward), camera x = body -y (right), camera y = body -z (down).
Eigen::Matrix3d forward_mount() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  return R;
}

Rig small_rig(double scale = 1.0) {
  Rig rig;
  const int w = static_cast<int>(160 * scale), h = static_cast<int>(120 * scale);
  const double c = 0.5 * scale - 0.5;  // pixel-centre convention when scaling
  rig.add_camera({"cam0",
                  make_camera_model("pinhole-radtan", w, h, {100.0 * scale, 100.0 * scale, 79.5 * scale + c, 59.5 * scale + c}, {}),
                  SE3(forward_mount(), Eigen::Vector3d::Zero())});
  // 190 deg image circle of radius 55 px inside a 160x120 image.
  rig.add_camera({"cam1",
                  make_camera_model("kannala-brandt", w, h, {33.2 * scale, 33.2 * scale, 79.5 * scale + c, 59.5 * scale + c},
                                    {0.0, 0.0, 0.0, 0.0}, 95.0 * M_PI / 180.0),
                  SE3(forward_mount(), Eigen::Vector3d(0.0, 0.05, 0.0))});
  return rig;
}

struct Scene {
  Scene() : world(make_room_world(3)), textures(world, options()) {}
  static TextureOptions options() {
    TextureOptions o;
    o.texels_per_metre = 120.0;
    return o;
  }
  World world;
  SceneTextures textures;
};

const Scene& scene() {
  static const Scene* s = new Scene();
  return *s;
}

RenderOptions noiseless() {
  RenderOptions o;
  o.sensor_noise_sigma = 0.0;
  o.fisheye_vignetting = 0.0;
  return o;
}

const SE3 kBodyPose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 1.5));

TEST(RigRenderer, FisheyeIsBlackOutsideTheImageCircle) {
  const RigRenderer renderer(scene().world, scene().textures, small_rig());
  const RenderedView view = renderer.render(1, kBodyPose, CameraLighting(), 5);
  const cv::Mat valid = renderer.valid_mask(1);
  int outside = 0, inside = 0, inside_nonzero = 0;
  for (int v = 0; v < valid.rows; ++v) {
    for (int u = 0; u < valid.cols; ++u) {
      const bool ok = valid.at<uint8_t>(v, u) != 0;
      Eigen::Vector3d b;
      EXPECT_EQ(ok, renderer.rig().model(1).unproject(Eigen::Vector2d(u, v), &b));
      if (!ok) {
        ++outside;
        EXPECT_EQ(view.image.at<uint8_t>(v, u), 0) << u << "," << v;
      } else {
        ++inside;
        inside_nonzero += view.image.at<uint8_t>(v, u) > 0;
      }
    }
  }
  // Image corners lie outside the circle; the circle itself is rendered.
  EXPECT_GT(outside, 2000);
  EXPECT_GT(inside, 8000);
  EXPECT_GT(inside_nonzero, inside * 99 / 100);
  EXPECT_EQ(valid.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(valid.at<uint8_t>(60, 80), 255);
}

TEST(RigRenderer, PinholeCoversTheWholeImageWithTexture) {
  const RigRenderer renderer(scene().world, scene().textures, small_rig());
  const RenderedView view = renderer.render(0, kBodyPose, CameraLighting(), 5);
  ASSERT_EQ(view.image.type(), CV_8UC1);
  ASSERT_EQ(view.image.size(), cv::Size(160, 120));
  EXPECT_EQ(cv::countNonZero(renderer.valid_mask(0)), 160 * 120);
  cv::Scalar mean, stddev;
  cv::meanStdDev(view.image, mean, stddev);
  EXPECT_GT(mean[0], 40.0);
  EXPECT_GT(stddev[0], 15.0);
  EXPECT_TRUE(view.depth_m.empty());
}

TEST(RigRenderer, DepthIsTheTrueZOfTheRayHits) {
  const RigRenderer renderer(scene().world, scene().textures, small_rig(), noiseless());
  const RenderedView view = renderer.render(0, kBodyPose, CameraLighting(), 5, true, DepthKind::kZ);
  ASSERT_EQ(view.depth_m.type(), CV_32F);
  const CameraModel& model = renderer.rig().model(0);
  const SE3 T_w_c = kBodyPose * renderer.rig().T_b_c(0);
  // Known answer: the rows just above the image centre see the wall x = 4 face on (above the
  // boxes, below the ceiling), where the z-depth of a camera at x = 0 is exactly 4 m.
  for (int v = 40; v <= 60; ++v) {
    for (int u = 20; u <= 140; ++u) EXPECT_NEAR(view.depth_m.at<float>(v, u), 4.0f, 2e-5) << u << "," << v;
  }
  // Everywhere: depth is the z of the hit point in the camera frame, the hit projects back to
  // its pixel, and incidence_cos matches the surface normal.
  int checked = 0;
  for (int v = 0; v < 120; v += 7) {
    for (int u = 0; u < 160; u += 7) {
      Eigen::Vector3d b;
      ASSERT_TRUE(model.unproject(Eigen::Vector2d(u, v), &b));
      RayHit hit;
      ASSERT_TRUE(scene().world.intersect(T_w_c.translation(), T_w_c.rotation() * b, &hit));
      const Eigen::Vector3d p_c = T_w_c.inverse() * hit.point_w;
      EXPECT_NEAR(view.depth_m.at<float>(v, u), p_c.z(), 1e-5 * p_c.z());
      Eigen::Vector2d uv;
      ASSERT_TRUE(model.project(p_c, &uv));
      EXPECT_NEAR(uv.x(), u, 1e-6);
      EXPECT_NEAR(uv.y(), v, 1e-6);
      EXPECT_NEAR(view.incidence_cos.at<float>(v, u), std::abs((T_w_c.rotation() * b).normalized().dot(hit.normal_w)), 1e-5);
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
  // Range depth: the distance along the ray.
  const RenderedView range = renderer.render(0, kBodyPose, CameraLighting(), 5, true, DepthKind::kRange);
  Eigen::Vector3d corner_bearing;
  ASSERT_TRUE(model.unproject(Eigen::Vector2d(0, 0), &corner_bearing));
  EXPECT_GT(range.depth_m.at<float>(0, 0), view.depth_m.at<float>(0, 0) * 1.1f);
  EXPECT_NEAR(range.depth_m.at<float>(0, 0) * corner_bearing.normalized().z(), view.depth_m.at<float>(0, 0), 1e-4);
}

TEST(RigRenderer, DepthTo16BitUsesScale5000AndZeroForInvalid) {
  cv::Mat depth = (cv::Mat_<float>(1, 5) << 0.0f, 1.0f, 2.5002f, 13.2f, -1.0f);
  const cv::Mat d16 = depth_to_uint16(depth);
  ASSERT_EQ(d16.type(), CV_16UC1);
  EXPECT_EQ(d16.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(d16.at<uint16_t>(0, 1), 5000);
  EXPECT_EQ(d16.at<uint16_t>(0, 2), 12501);
  EXPECT_EQ(d16.at<uint16_t>(0, 3), 0);  // beyond 65535 / 5000 = 13.1 m
  EXPECT_EQ(d16.at<uint16_t>(0, 4), 0);
  EXPECT_THROW(depth_to_uint16(cv::Mat(2, 2, CV_8UC1)), Error);
}

TEST(RigRenderer, LightingGainGammaOffsetAndBlack) {
  const RigRenderer renderer(scene().world, scene().textures, small_rig(), noiseless());
  const cv::Mat base = renderer.render(0, kBodyPose, CameraLighting(), 1).image;
  CameraLighting half;
  half.gain = 0.5;
  const cv::Mat dark = renderer.render(0, kBodyPose, half, 1).image;
  cv::Mat expected;
  base.convertTo(expected, CV_8U, 0.5);
  EXPECT_LE(cv::norm(dark, expected, cv::NORM_INF), 1.0);
  CameraLighting offset;
  offset.offset = 20.0;
  offset.gamma = 2.0;
  const cv::Mat gamma = renderer.render(0, kBodyPose, offset, 1).image;
  for (int v = 0; v < 120; v += 13) {
    for (int u = 0; u < 160; u += 13) {
      const double x = base.at<uint8_t>(v, u) / 255.0;
      EXPECT_NEAR(gamma.at<uint8_t>(v, u), std::min(255.0, 255.0 * x * x + 20.0), 1.6);
    }
  }
  CameraLighting black;
  black.black = true;
  EXPECT_EQ(cv::countNonZero(renderer.render(0, kBodyPose, black, 1).image), 0);
  CameraLighting bad;
  bad.gamma = 0.0;
  EXPECT_THROW(renderer.render(0, kBodyPose, bad, 1), Error);
}

TEST(RigRenderer, NoiseIsSeededAndSmallAndThreadsDoNotChangeTheImage) {
  RenderOptions one_thread;
  one_thread.threads = 1;
  one_thread.sensor_noise_sigma = 1.5;
  RenderOptions two_threads = one_thread;
  two_threads.threads = 2;
  const RigRenderer r1(scene().world, scene().textures, small_rig(), one_thread);
  const RigRenderer r2(scene().world, scene().textures, small_rig(), two_threads);
  const cv::Mat a = r1.render(1, kBodyPose, CameraLighting(), 77).image;
  const cv::Mat b = r2.render(1, kBodyPose, CameraLighting(), 77).image;
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  const cv::Mat c = r1.render(1, kBodyPose, CameraLighting(), 78).image;
  cv::Mat diff;
  cv::absdiff(a, c, diff);
  diff.convertTo(diff, CV_64F);
  const double rms = std::sqrt(diff.dot(diff) / cv::countNonZero(r1.valid_mask(1)));
  EXPECT_GT(rms, 1.5);  // two independent draws: sqrt(2) * 1.5 = 2.1 gray levels
  EXPECT_LT(rms, 3.0);
}

TEST(RigRenderer, VignettingDarkensTheFisheyeRim) {
  RenderOptions vignetting = noiseless();
  vignetting.fisheye_vignetting = 0.4;
  const RigRenderer plain(scene().world, scene().textures, small_rig(), noiseless());
  const RigRenderer dim(scene().world, scene().textures, small_rig(), vignetting);
  const cv::Mat a = plain.render(1, kBodyPose, CameraLighting(), 1).image;
  const cv::Mat b = dim.render(1, kBodyPose, CameraLighting(), 1).image;
  EXPECT_LE(std::abs(a.at<uint8_t>(60, 80) - b.at<uint8_t>(60, 80)), 1);  // centre untouched
  // Near the rim (radius ~53 of 55 px) the gray level drops by about 1 - 0.4 * 0.93.
  double sum_a = 0, sum_b = 0;
  for (int v = 50; v < 70; ++v) {
    sum_a += a.at<uint8_t>(v, 80 - 53) + a.at<uint8_t>(v, 80 + 53);
    sum_b += b.at<uint8_t>(v, 80 - 53) + b.at<uint8_t>(v, 80 + 53);
  }
  EXPECT_NEAR(sum_b / sum_a, 1.0 - 0.4 * (53.0 * 53.0) / (55.5 * 55.5), 0.05);
}

// Anti-aliasing: an image rendered at half resolution matches the full-resolution rendering
// box-filtered down, much better than point sampling the finest texture level would.
TEST(RigRenderer, FootprintFilteringAntiAliases) {
  const RigRenderer full(scene().world, scene().textures, small_rig(2.0), noiseless());
  const RigRenderer half(scene().world, scene().textures, small_rig(1.0), noiseless());
  // Looking down at the floor at a grazing angle, where aliasing is worst.
  const SE3 pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(-3.0, 0.0, 2.5));
  const cv::Mat big = full.render(0, pose, CameraLighting(), 1).image;
  const cv::Mat small = half.render(0, pose, CameraLighting(), 1).image;
  cv::Mat down;
  cv::resize(big, down, small.size(), 0, 0, cv::INTER_AREA);
  cv::Mat diff;
  cv::absdiff(down, small, diff);
  cv::Mat small_f, down_f;
  small.convertTo(small_f, CV_64F);
  cv::Scalar m, s;
  cv::meanStdDev(small_f, m, s);
  EXPECT_GT(s[0], 10.0);  // there is texture to alias
  EXPECT_LT(cv::mean(diff)[0], 0.22 * s[0]) << "mean abs diff " << cv::mean(diff)[0] << " image stddev " << s[0];
}

// The renderer's own ray-rectangle test (precomputed per-frame terms) finds the same hits as
// World::intersect on every pixel of both camera types.
TEST(RigRenderer, FastIntersectionEqualsWorldIntersect) {
  RenderOptions exact = noiseless();
  exact.exact_world_intersect = true;
  const RigRenderer fast(scene().world, scene().textures, small_rig(), noiseless());
  const RigRenderer reference(scene().world, scene().textures, small_rig(), exact);
  for (const SE3& pose : {kBodyPose, SE3(Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()).toRotationMatrix(),
                                         Eigen::Vector3d(2.5, -1.7, 1.2))}) {
    for (std::size_t k = 0; k < 2; ++k) {
      const RenderedView a = fast.render(k, pose, CameraLighting(), 1, true, DepthKind::kRange);
      const RenderedView b = reference.render(k, pose, CameraLighting(), 1, true, DepthKind::kRange);
      cv::Mat diff;
      cv::absdiff(a.image, b.image, diff);
      EXPECT_LE(cv::norm(diff, cv::NORM_INF), 1.0);
      EXPECT_LE(cv::countNonZero(diff), static_cast<int>(diff.total() / 1000));
      EXPECT_LE(cv::norm(a.depth_m, b.depth_m, cv::NORM_INF), 1e-5);
      EXPECT_GT(cv::countNonZero(a.depth_m), static_cast<int>(a.depth_m.total() * 4 / 10));
    }
  }
}

TEST(RigRenderer, RejectsTexturesOfAnotherWorld) {
  World other;
  other.quads.push_back(make_quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 1.0, 1.0, 1));
  EXPECT_THROW(RigRenderer(other, scene().textures, small_rig()), Error);
}

}  // namespace
}  // namespace geoflow
