#include "sim/depth_noise.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace geoflow
