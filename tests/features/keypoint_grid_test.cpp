// The keypoint grid answers radius/octave queries exactly like a linear scan.
#include "features/keypoint_grid.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "common/error.h"

namespace geoflow {
namespace {

TEST(KeypointGrid, AgreesWithLinearScan) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<float> u(-0.5f, 639.5f), v(-0.5f, 479.5f), r(0.0f, 60.0f);
  std::vector<Keypoint> kps(800);
  for (Keypoint& kp : kps) {
    kp.uv = Eigen::Vector2f(u(rng), v(rng));
    kp.octave = static_cast<int>(rng() % 8);
  }
  for (float cell : {5.0f, 16.0f, 100.0f, 1000.0f}) {
    const KeypointGrid grid(kps, 640, 480, cell);
    EXPECT_EQ(grid.size(), kps.size());
    for (int q = 0; q < 200; ++q) {
      // Centres also outside the image.
      const Eigen::Vector2f c(u(rng) * 1.2f - 60.0f, v(rng) * 1.2f - 40.0f);
      const float radius = r(rng);
      const int lo = static_cast<int>(rng() % 4), hi = lo + static_cast<int>(rng() % 5);
      std::vector<int> expected;
      for (std::size_t i = 0; i < kps.size(); ++i) {
        if (kps[i].octave >= lo && kps[i].octave <= hi && (kps[i].uv - c).norm() <= radius) {
          expected.push_back(static_cast<int>(i));
        }
      }
      EXPECT_EQ(grid.query(c, radius, lo, hi), expected) << "cell " << cell;
    }
  }
}

TEST(KeypointGrid, HandlesUnknownSizeOutsidePointsAndBadQueries) {
  std::vector<Keypoint> kps(3);
  kps[0].uv = Eigen::Vector2f(-3.0f, -2.0f);  // outside the image
  kps[1].uv = Eigen::Vector2f(900.0f, 700.0f);
  kps[2].uv = Eigen::Vector2f(10.0f, 10.0f);
  const KeypointGrid sized(kps, 640, 480);
  EXPECT_EQ(sized.query({-3.0f, -2.0f}, 0.5f), std::vector<int>({0}));
  EXPECT_EQ(sized.query({900.0f, 700.0f}, 1.0f), std::vector<int>({1}));
  const KeypointGrid unsized(kps, 0, 0);
  EXPECT_EQ(unsized.query({900.0f, 700.0f}, 1.0f), std::vector<int>({1}));
  EXPECT_EQ(unsized.query({0.0f, 0.0f}, 20.0f), std::vector<int>({0, 2}));
  EXPECT_TRUE(sized.query({10.0f, 10.0f}, -1.0f).empty());
  EXPECT_TRUE(sized.query({NAN, 10.0f}, 5.0f).empty());
  EXPECT_TRUE(KeypointGrid().query({0.0f, 0.0f}, 5.0f).empty());
  EXPECT_THROW(KeypointGrid(kps, 640, 480, 0.0f), Error);
}

}  // namespace
}  // namespace geoflow
