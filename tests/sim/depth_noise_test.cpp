#include "sim/depth_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common/error.h"

namespace geoflow {
namespace {

TEST(DepthNoise, SigmaFollowsTheQuadraticModel) {
  const DepthNoiseOptions o;
  EXPECT_DOUBLE_EQ(depth_noise_sigma(o, 0.4), 0.0012);
  EXPECT_NEAR(depth_noise_sigma(o, 3.0), 0.0012 + 0.0019 * 2.6 * 2.6, 1e-12);
}

TEST(DepthNoise, NoiseGrowsWithDepthAndIsUnbiased) {
  DepthNoiseOptions o;
  o.subpixel_steps = 0.0;  // Gaussian part only
  for (double z : {1.0, 4.0}) {
    const cv::Mat depth(200, 200, CV_32F, cv::Scalar(z));
    const cv::Mat noisy = apply_depth_noise(depth, cv::Mat(), o, 7);
    cv::Mat valid = noisy > 0;
    cv::Scalar mean, stddev;
    cv::meanStdDev(noisy, mean, stddev, valid);
    EXPECT_GT(cv::countNonZero(valid), 39000);  // no holes on a flat face-on wall (but its border)
    EXPECT_NEAR(mean[0], z, 3.0 * depth_noise_sigma(o, z) / 150.0 + 1e-6);
    EXPECT_NEAR(stddev[0], depth_noise_sigma(o, z), 0.05 * depth_noise_sigma(o, z));
  }
}

TEST(DepthNoise, DisparityQuantisationMakesDiscreteLevels) {
  DepthNoiseOptions o;
  o.sigma_base = 0.0;
  o.sigma_quadratic = 0.0;
  const cv::Mat depth(10, 10, CV_32F, cv::Scalar(3.0));
  const cv::Mat q = apply_depth_noise(depth, cv::Mat(), o, 1);
  // 3 m -> disparity 14.5 px, a multiple of 1/8: reads back exactly; 3.05 m snaps to a level.
  EXPECT_NEAR(q.at<float>(5, 5), 3.0, 1e-6);
  const cv::Mat q2 = apply_depth_noise(cv::Mat(10, 10, CV_32F, cv::Scalar(3.05)), cv::Mat(), o, 1);
  const double d = o.focal_baseline_px_m / q2.at<float>(5, 5) * o.subpixel_steps;
  EXPECT_NEAR(d, std::round(d), 1e-4);
  EXPECT_NEAR(q2.at<float>(5, 5), 3.05, 0.02);
}

TEST(DepthNoise, HolesAtGrazingAnglesEdgesAndOutOfRange) {
  DepthNoiseOptions o;
  cv::Mat depth(100, 100, CV_32F, cv::Scalar(2.0));
  depth(cv::Rect(50, 0, 50, 100)).setTo(4.0);   // a depth edge at column 50
  depth(cv::Rect(0, 0, 10, 10)).setTo(20.0);    // beyond the range
  cv::Mat cosine(100, 100, CV_32F, cv::Scalar(0.9));
  cosine(cv::Rect(0, 90, 100, 10)).setTo(0.05);  // grazing rows
  const cv::Mat noisy = apply_depth_noise(depth, cosine, o, 3);
  EXPECT_EQ(cv::countNonZero(noisy(cv::Rect(0, 90, 100, 10))), 0);
  EXPECT_EQ(cv::countNonZero(noisy(cv::Rect(0, 0, 10, 10))), 0);
  const int edge_valid = cv::countNonZero(noisy(cv::Rect(49, 20, 2, 60)));
  EXPECT_GT(edge_valid, 20);   // holes with probability 0.6 of 120 pixels
  EXPECT_LT(edge_valid, 75);
  EXPECT_GT(cv::countNonZero(noisy(cv::Rect(20, 20, 20, 60))), 1190);  // away from edges
  // Deterministic for a seed, different for another.
  EXPECT_EQ(cv::norm(noisy, apply_depth_noise(depth, cosine, o, 3), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(noisy, apply_depth_noise(depth, cosine, o, 4), cv::NORM_INF), 0.0);
  EXPECT_THROW(apply_depth_noise(cv::Mat(4, 4, CV_8UC1), cv::Mat(), o, 1), Error);
  EXPECT_THROW(apply_depth_noise(depth, cv::Mat(4, 4, CV_32F), o, 1), Error);
}

// Kinect v1 (Khoshelham & Elberink's quadratic law): the measured std of the noise on a flat
// wall grows as z^2 (x4 per doubling of z), without the disparity steps and with them.
TEST(DepthNoise, KinectNoiseStdGrowsWithTheSquareOfTheDepth) {
  DepthNoiseOptions o = kinect_v1_depth_noise();
  EXPECT_NEAR(depth_noise_sigma(o, 2.0), 1.425e-3 * 4.0, 1e-12);
  for (double steps : {0.0, 8.0}) {
    o.subpixel_steps = steps;
    double previous = 0.0;
    for (double z : {1.0, 2.0, 4.0}) {
      const cv::Mat depth(300, 300, CV_32F, cv::Scalar(z));
      const cv::Mat noisy = apply_depth_noise(depth, cv::Mat(), o, 11);
      const cv::Mat valid = noisy > 0;
      cv::Scalar mean, stddev;
      cv::meanStdDev(noisy, mean, stddev, valid);
      // Quantisation adds the variance of the depth step (z^2 / (f b * steps))^2 / 12.
      const double step = steps > 0.0 ? z * z / (o.focal_baseline_px_m * steps) : 0.0;
      const double expected = std::sqrt(std::pow(1.425e-3 * z * z, 2) + step * step / 12.0);
      std::printf("steps %.0f z %.0f m: std %.5f m, model %.5f m, mean error %.5f m\n", steps, z, stddev[0], expected,
                  mean[0] - z);
      EXPECT_NEAR(stddev[0], expected, 0.06 * expected) << "z " << z;
      EXPECT_NEAR(mean[0], z, 0.01 * expected + 3.0 * expected / 300.0) << "z " << z;
      if (steps == 0.0 && previous > 0.0) {
        EXPECT_NEAR(stddev[0] / previous, 4.0, 0.25);
      }
      previous = stddev[0];
    }
  }
}

TEST(DepthNoise, KinectHolesAtDiscontinuitiesOnDarkSurfacesAndBeyondRange) {
  const DepthNoiseOptions o = kinect_v1_depth_noise();
  cv::Mat depth(120, 120, CV_32F, cv::Scalar(1.5));
  depth(cv::Rect(60, 0, 60, 120)).setTo(3.0);   // a discontinuity at column 60
  depth(cv::Rect(0, 110, 120, 10)).setTo(6.0);  // beyond the 4.5 m range
  cv::Mat albedo(120, 120, CV_8UC1, cv::Scalar(150));
  albedo(cv::Rect(10, 10, 30, 30)).setTo(20);  // a dark patch
  const cv::Mat noisy = apply_depth_noise(depth, cv::Mat(), o, 5, albedo);
  const int dark_valid = cv::countNonZero(noisy(cv::Rect(10, 10, 30, 30)));
  EXPECT_GT(dark_valid, 45);  // 10 % of 900 kept
  EXPECT_LT(dark_valid, 140);
  EXPECT_EQ(cv::countNonZero(noisy(cv::Rect(0, 110, 120, 10))), 0);
  const int edge_valid = cv::countNonZero(noisy(cv::Rect(59, 10, 2, 90)));
  EXPECT_GT(edge_valid, 18);  // 20 % of 180 kept
  EXPECT_LT(edge_valid, 55);
  EXPECT_GT(cv::countNonZero(noisy(cv::Rect(70, 10, 40, 90))), 3595);  // bright, flat, in range: kept
  // Without an albedo image the dark patch keeps its depth; a wrong albedo type is an error.
  EXPECT_GT(cv::countNonZero(apply_depth_noise(depth, cv::Mat(), o, 5)(cv::Rect(10, 10, 30, 30))), 895);
  EXPECT_THROW(apply_depth_noise(depth, cv::Mat(), o, 5, cv::Mat(120, 120, CV_32F)), Error);
}

}  // namespace
}  // namespace geoflow
