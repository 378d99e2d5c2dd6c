#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/core.hpp>

#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"
#include "sim/sim_random.h"

namespace geoflow {
namespace {

// The Kinect preset at a small scale, with a renderer of its world.
struct KinectScene {
  KinectScene() : spec(make_spec()), textures(spec.world, spec.textures), renderer(spec.world, textures, spec.rig, options()) {}
  static SequenceSpec make_spec() {
    SequenceOptions o;
    o.seconds = 3.0;
    o.image_scale = 0.25;
    o.texels_per_metre = 100.0;
    return make_sequence_preset("room-rgbd-kinect", o);
  }
  static RenderOptions options() {
    RenderOptions r;
    r.threads = 1;
    return r;
  }
  SequenceSpec spec;
  SceneTextures textures;
  RigRenderer renderer;
};

// The depth frame is the scene 8 ms after the image stamp (exact depth without the noise model),
// not the scene at the stamp, and a dropped frame is all zeros.
TEST(SensorDepth, RenderedAtTheDepthOffsetAndSometimesDropped) {
  KinectScene scene;
  SequenceSpec spec = scene.spec;
  spec.add_depth_noise = false;
  ASSERT_EQ(spec.depth_time_offset_ns, 8000000);
  const int64_t t = spec.trajectory->start_ns() + 2'000'000'000LL;  // turning fast by then
  int dropped = 0, kept = 0;
  for (uint64_t seed = 0; seed < 400; ++seed) {
    const cv::Mat depth = render_sensor_depth(spec, scene.renderer, 0, t, DepthKind::kZ, derive_seed(99, seed));
    if (cv::countNonZero(depth) == 0) {
      ++dropped;
      continue;
    }
    if (kept++ > 0) continue;  // the geometry check once
    const cv::Mat late = scene.renderer.render(0, spec.trajectory->at(t + spec.depth_time_offset_ns).T_w_b,
                                               CameraLighting(), 1, true).depth_m;
    const cv::Mat on_time = scene.renderer.render(0, spec.trajectory->at(t).T_w_b, CameraLighting(), 1, true).depth_m;
    EXPECT_EQ(cv::norm(depth, late, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(depth, on_time, cv::NORM_L1) / depth.total(), 1e-3);  // mean |dz| > 1 mm
  }
  std::printf("dropped %d of 400 depth frames\n", dropped);
  EXPECT_GE(dropped, 2);  // 2 % of 400: 8 expected
  EXPECT_LE(dropped, 18);
  // With the Kinect model: holes on dark surfaces, at edges and beyond 4.5 m, none deeper.
  const cv::Mat noisy = render_sensor_depth(scene.spec, scene.renderer, 0, t, DepthKind::kZ, derive_seed(99, 1000));
  const cv::Mat exact = scene.renderer.render(0, spec.trajectory->at(t + spec.depth_time_offset_ns).T_w_b,
                                              CameraLighting(), 1, true).depth_m;
  double max_depth = 0.0;
  cv::minMaxLoc(noisy, nullptr, &max_depth);
  EXPECT_LE(max_depth, 4.5);
  EXPECT_LT(cv::countNonZero(noisy), cv::countNonZero(exact));
  EXPECT_GT(cv::countNonZero(noisy), 0.3 * cv::countNonZero(exact));
}

}  // namespace
}  // namespace geoflow
