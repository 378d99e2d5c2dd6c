#include "sim/exposure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "sim/rig_presets.h"
#include "sim/world.h"

namespace geoflow {
namespace {

constexpr double kFocal = 100.0;

// The body at a fixed point, yawing at a constant rate from yaw 0 at t = 0.
class YawingBody : public SimTrajectory {
 public:
  YawingBody(Eigen::Vector3d position, double rate) : position_(std::move(position)), rate_(rate) {}
  BodyState at(int64_t t_ns) const override {
    BodyState s;
    s.t_ns = t_ns;
    s.T_w_b = SE3(Eigen::AngleAxisd(rate_ * 1e-9 * static_cast<double>(t_ns), Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                  position_);
    s.omega_b = Eigen::Vector3d(0.0, 0.0, rate_);
    return s;
  }
  int64_t start_ns() const override { return -1000000000; }
  int64_t end_ns() const override { return 1000000000; }

 private:
  Eigen::Vector3d position_;
  double rate_;
};

Rig forward_camera(int width = 160, int height = 120) {
  Rig rig;
  rig.add_camera({"cam0",
                  make_camera_model("pinhole-radtan", width, height,
                                    {kFocal, kFocal, 0.5 * (width - 1), 0.5 * (height - 1)}, {}),
                  SE3(camera_mount_rotation(0.0, 0.0), Eigen::Vector3d::Zero())});
  return rig;
}

RenderOptions noiseless() {
  RenderOptions o;
  o.sensor_noise_sigma = 0.0;
  o.threads = 1;
  return o;
}

TextureOptions coarse_textures() {
  TextureOptions o;
  o.texels_per_metre = 120.0;
  return o;
}

// Sub-pixel horizontal shift s minimising sum (a(u) - b(u - s))^2 over rows [v0, v1).
double horizontal_shift(const cv::Mat& a, const cv::Mat& b, int v0, int v1, int max_shift) {
  std::vector<double> cost;
  for (int s = -max_shift; s <= max_shift; ++s) {
    double sum = 0.0;
    for (int v = v0; v < v1; ++v) {
      for (int u = max_shift; u < a.cols - max_shift; ++u) {
        const double d = static_cast<double>(a.at<uint8_t>(v, u)) - b.at<uint8_t>(v, u - s);
        sum += d * d;
      }
    }
    cost.push_back(sum);
  }
  const int best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  if (best == 0 || best + 1 == static_cast<int>(cost.size())) return best - max_shift;
  const double l = cost[best - 1], c = cost[best], r = cost[best + 1];
  return best - max_shift + 0.5 * (l - r) / (l - 2.0 * c + r);
}

TEST(Exposure, InactiveTimingIsThePlainRender) {
  const World world = make_room_world(3);
  const SceneTextures textures(world, coarse_textures());
  const RigRenderer renderer(world, textures, forward_camera(), noiseless());
  const YawingBody body(Eigen::Vector3d(0.0, 0.0, 1.5), 1.0);
  const cv::Mat exposed = render_exposed(renderer, 0, body, 12345, CameraLighting(), 7, ExposureTiming());
  const cv::Mat plain = renderer.render(0, body.at(12345).T_w_b, CameraLighting(), 7).image;
  EXPECT_EQ(cv::norm(exposed, plain, cv::NORM_INF), 0.0);
  ExposureTiming bad;
  bad.blur_samples = 0;
  EXPECT_THROW(render_exposed(renderer, 0, body, 0, CameraLighting(), 7, bad), Error);
  bad = ExposureTiming();
  bad.line_delay_s = -1e-5;
  EXPECT_THROW(check_exposure_timing(bad), Error);
}

// Each row of a rolling-shutter image is the global-shutter image at that row's time, and rows
// above and below the middle shift by the pan during the readout: fx * rate * row offset.
TEST(Exposure, RollingShutterRowsShiftByTheMotionDuringReadout) {
  const World world = make_room_world(3);
  const SceneTextures textures(world, coarse_textures());
  const RigRenderer renderer(world, textures, forward_camera(), noiseless());
  const double rate = 2.0;  // rad/s
  const YawingBody body(Eigen::Vector3d(0.0, 0.0, 1.5), rate);
  ExposureTiming timing;
  timing.line_delay_s = 0.2e-3;  // 24 ms readout of 120 rows
  timing.rows_per_band = 1;
  const cv::Mat rolling = render_exposed(renderer, 0, body, 0, CameraLighting(), 7, timing);
  const cv::Mat global = renderer.render(0, body.at(0).T_w_b, CameraLighting(), 7).image;
  for (int v : {0, 37, 59, 60, 119}) {
    const int64_t t = std::llround(timing.row_offset_s(v, 120) * 1e9);
    const cv::Mat at_row_time = renderer.render(0, body.at(t).T_w_b, CameraLighting(), 7).image;
    EXPECT_EQ(cv::norm(rolling.row(v), at_row_time.row(v), cv::NORM_INF), 0.0) << "row " << v;
  }
  // Rows 10-20 are exposed ~9 ms before the stamp, rows 100-110 ~9 ms after: the pan of
  // fx * rate * dt = 1.8 px moves their content in opposite directions.
  for (int v0 : {10, 100}) {
    const double dt = timing.row_offset_s(v0 + 4.5, 120);
    const double shift = horizontal_shift(rolling, global, v0, v0 + 10, 6);
    EXPECT_NEAR(std::abs(shift), kFocal * rate * std::abs(dt), 0.3) << "rows from " << v0;
    EXPECT_GT(std::abs(shift), 1.2);
    if (v0 == 10) {
      EXPECT_NEAR(shift + horizontal_shift(rolling, global, 100, 110, 6), 0.0, 0.3);
    }
  }
  // The middle rows barely move.
  EXPECT_LT(std::abs(horizontal_shift(rolling, global, 55, 65, 6)), 0.3);
}

// 10-90 % rise (pixels) of the first step from dark to bright along one image row.
double edge_width(const cv::Mat& image, int row) {
  cv::Mat line;
  image.row(row).convertTo(line, CV_64F);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(line, &lo, &hi);
  const double t10 = lo + 0.1 * (hi - lo), t90 = lo + 0.9 * (hi - lo);
  auto crossing = [&](double level) {
    for (int u = 1; u < line.cols; ++u) {
      const double a = line.at<double>(0, u - 1), b = line.at<double>(0, u);
      if (a < level && b >= level) return u - 1 + (level - a) / (b - a);
    }
    return -1.0;
  };
  return crossing(t90) - crossing(t10);
}

// A flat gray panel 3 m ahead, nothing behind: its left edge is a clean step whose width grows
// with the pan during the exposure (fx * rate * exposure pixels, a box blur).
TEST(Exposure, MotionBlurWidensAMovingEdgeWithTheExposure) {
  World world;
  world.quads.push_back(make_quad(Eigen::Vector3d(3.0, 0.3, 0.5), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1),
                                  2.0, 2.0, 5, QuadKind::kWall));
  world.quads.back().low_texture = true;
  const SceneTextures textures(world, coarse_textures());
  const RigRenderer renderer(world, textures, forward_camera(), noiseless());
  const double rate = 2.0;
  const YawingBody body(Eigen::Vector3d(0.0, 0.0, 1.5), rate);
  std::vector<double> widths;
  for (double exposure : {0.0, 0.02, 0.04}) {
    ExposureTiming timing;
    timing.exposure_s = exposure;
    timing.blur_samples = 9;
    const cv::Mat image = render_exposed(renderer, 0, body, 0, CameraLighting(), 7, timing);
    const double width = edge_width(image, 60);
    const double blur_px = kFocal * rate * exposure;
    std::printf("exposure %.0f ms: edge width %.2f px (pan during exposure %.1f px)\n", 1e3 * exposure, width, blur_px);
    if (exposure == 0.0) {
      EXPECT_LT(width, 1.5);
    } else {
      EXPECT_GT(width, 0.6 * blur_px);
      EXPECT_LT(width, 0.9 * blur_px + 1.5);
    }
    widths.push_back(width);
  }
  EXPECT_LT(widths[0], widths[1]);
  EXPECT_LT(widths[1], widths[2]);
}

TEST(Exposure, BlurKeepsTheConfiguredNoiseLevel) {
  World world;
  world.quads.push_back(make_quad(Eigen::Vector3d(3.0, 4.0, -2.0), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1),
                                  8.0, 8.0, 5, QuadKind::kWall));
  world.quads.back().low_texture = true;
  const SceneTextures textures(world, coarse_textures());
  RenderOptions o = noiseless();
  o.sensor_noise_sigma = 3.0;
  const RigRenderer renderer(world, textures, forward_camera(), o);
  const YawingBody still(Eigen::Vector3d(0.0, 0.0, 1.5), 0.0);
  ExposureTiming timing;
  timing.exposure_s = 0.02;
  timing.blur_samples = 9;
  CameraLighting lighting;
  lighting.gain = 0.0;  // flat 100 gray: only the noise varies
  lighting.offset = 100.0;
  const cv::Mat image = render_exposed(renderer, 0, still, 0, lighting, 11, timing);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_NEAR(mean[0], 100.0, 0.2);
  EXPECT_NEAR(stddev[0], 3.0, 0.35);  // 8-bit rounding of each sub-exposure adds a little
}

}  // namespace
}  // namespace geoflow
