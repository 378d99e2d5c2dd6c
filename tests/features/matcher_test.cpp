// Descriptor distances and matchers: Hamming and L2 against OpenCV, ratio test, cross-check,
// maximum distance, guided window search and the rotation-consistency filter.
#include "features/matcher.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "common/error.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

cv::Mat random_binary(int rows, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat d(rows, 32, CV_8UC1);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(rng));
  }
  return d;
}

// Copies `src` and flips `bits` distinct random bits of the row.
cv::Mat flip_bits(const cv::Mat& src, int bits, std::mt19937_64* rng) {
  cv::Mat out = src.clone();
  std::vector<int> order(256);
  for (int i = 0; i < 256; ++i) order[static_cast<std::size_t>(i)] = i;
  std::shuffle(order.begin(), order.end(), *rng);
  for (int k = 0; k < bits; ++k) {
    const int bit = order[static_cast<std::size_t>(k)];
    out.at<uint8_t>(0, bit / 8) ^= static_cast<uint8_t>(1u << (bit % 8));
  }
  return out;
}

FeatureSet binary_set(const cv::Mat& descriptors) {
  FeatureSet f;
  f.kind = DescriptorKind::kBinary256;
  f.descriptors = descriptors;
  f.keypoints.resize(static_cast<std::size_t>(descriptors.rows));
  for (int i = 0; i < descriptors.rows; ++i) {
    f.keypoints[static_cast<std::size_t>(i)].uv = Eigen::Vector2f(10.0f * i, 5.0f);
  }
  return f;
}

TEST(Matcher, HammingDistanceEqualsOpenCvNorm) {
  const cv::Mat a = random_binary(50, 1), b = random_binary(50, 2);
  const OrbFrontend orb;
  for (int i = 0; i < 50; ++i) {
    const double expected = cv::norm(a.row(i), b.row(i), cv::NORM_HAMMING);
    EXPECT_EQ(orb.descriptor_distance(a.row(i), b.row(i)), expected);
    EXPECT_EQ(descriptor_distance(DescriptorKind::kBinary256, a.row(i), b.row(i)), expected);
    EXPECT_EQ(hamming_distance(a.ptr<uint8_t>(i), b.ptr<uint8_t>(i), 32),
              static_cast<int>(expected));
  }
  EXPECT_EQ(orb.descriptor_distance(a.row(3), a.row(3)), 0.0);
  // Odd lengths go through the byte tail.
  EXPECT_EQ(hamming_distance(a.ptr<uint8_t>(0), b.ptr<uint8_t>(0), 13),
            static_cast<int>(
                cv::norm(a.row(0).colRange(0, 13), b.row(0).colRange(0, 13), cv::NORM_HAMMING)));
  cv::Mat all_ones(1, 32, CV_8UC1, cv::Scalar(255)), zeros(1, 32, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(orb.descriptor_distance(all_ones, zeros), 256.0);
}

TEST(Matcher, FloatDistanceIsEuclidean) {
  cv::Mat a(20, 64, CV_32F), b(30, 64, CV_32F);
  cv::RNG rng(4);
  rng.fill(a, cv::RNG::NORMAL, 0.0, 1.0);
  rng.fill(b, cv::RNG::NORMAL, 0.0, 1.0);
  const cv::Mat d = distance_matrix(DescriptorKind::kFloat, a, b);
  ASSERT_EQ(d.rows, 20);
  ASSERT_EQ(d.cols, 30);
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 30; ++j) {
      const double expected = cv::norm(a.row(i), b.row(j), cv::NORM_L2);
      EXPECT_NEAR(descriptor_distance(DescriptorKind::kFloat, a.row(i), b.row(j)), expected,
                  1e-6 * (1 + expected));
      EXPECT_NEAR(d.at<float>(i, j), expected, 1e-4 * (1 + expected));
    }
  }
}

TEST(Matcher, DistanceMatrixMatchesPairwiseHamming) {
  const cv::Mat a = random_binary(7, 5), b = random_binary(9, 6);
  const cv::Mat d = distance_matrix(DescriptorKind::kBinary256, a, b);
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 9; ++j)
      EXPECT_EQ(d.at<float>(i, j), cv::norm(a.row(i), b.row(j), cv::NORM_HAMMING));
  }
}

TEST(Matcher, RejectsMismatchedDescriptors) {
  const cv::Mat bin = random_binary(2, 1);
  cv::Mat flt(2, 32, CV_32F, cv::Scalar(0));
  EXPECT_THROW(descriptor_distance(DescriptorKind::kBinary256, bin.row(0), flt.row(0)), Error);
  EXPECT_THROW(
      descriptor_distance(DescriptorKind::kBinary256, bin.row(0), bin.row(0).colRange(0, 16)),
      Error);
  EXPECT_THROW(descriptor_distance(DescriptorKind::kFloat, bin.row(0), bin.row(1)), Error);
  EXPECT_THROW(distance_matrix(DescriptorKind::kBinary256, bin, flt), Error);
  FeatureSet a = binary_set(bin);
  FeatureSet b;
  b.kind = DescriptorKind::kFloat;
  b.descriptors = flt;
  b.keypoints.resize(2);
  EXPECT_THROW(match_brute_force(a, b, MatchOptions()), Error);
  FeatureSet broken = binary_set(bin);
  broken.keypoints.pop_back();
  EXPECT_THROW(match_brute_force(a, broken, MatchOptions()), Error);
}

// Query i is a noisy copy of train perm[i]; extra unrelated train rows are distractors.
struct PlantedPair {
  FeatureSet query, train;
  std::vector<int> truth;  // train index of each query
};

PlantedPair planted(int n, int distractors, int noise_bits, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const cv::Mat base = random_binary(n + distractors, seed + 100);
  std::vector<int> perm(static_cast<std::size_t>(n + distractors));
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int>(i);
  std::shuffle(perm.begin(), perm.end(), rng);
  PlantedPair p;
  cv::Mat q(n, 32, CV_8UC1);
  for (int i = 0; i < n; ++i) {
    flip_bits(base.row(perm[static_cast<std::size_t>(i)]), noise_bits, &rng).copyTo(q.row(i));
    p.truth.push_back(perm[static_cast<std::size_t>(i)]);
  }
  p.query = binary_set(q);
  p.train = binary_set(base);
  return p;
}

TEST(Matcher, BruteForceFindsPlantedCorrespondences) {
  const PlantedPair p = planted(100, 50, 20, 8);
  const std::vector<Match> m = match_brute_force(p.query, p.train, MatchOptions());
  ASSERT_EQ(m.size(), 100u);  // 20 of 256 bits apart vs ~128 for unrelated rows
  for (const Match& x : m) {
    EXPECT_EQ(x.train, p.truth[static_cast<std::size_t>(x.query)]);
    EXPECT_EQ(x.distance, 20.0f);
  }
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_LT(m[i - 1].query, m[i].query);

  MatchOptions strict;
  strict.max_distance = 19.0;
  EXPECT_TRUE(match_brute_force(p.query, p.train, strict).empty());
}

TEST(Matcher, BruteForceMatchesFloatDescriptors) {
  // Learned-descriptor path: unit vectors, queries are noisy copies of shuffled train rows.
  cv::RNG rng(17);
  cv::Mat train(80, 128, CV_32F);
  rng.fill(train, cv::RNG::NORMAL, 0.0, 1.0);
  for (int i = 0; i < train.rows; ++i) cv::normalize(train.row(i), train.row(i));
  std::vector<int> truth(60);
  cv::Mat query(60, 128, CV_32F);
  for (int i = 0; i < 60; ++i) {
    truth[static_cast<std::size_t>(i)] = (i * 37) % 80;
    cv::Mat noise(1, 128, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.02);
    cv::Mat row = train.row(truth[static_cast<std::size_t>(i)]) + noise;
    cv::normalize(row, query.row(i));
  }
  FeatureSet a, b;
  a.kind = b.kind = DescriptorKind::kFloat;
  a.descriptors = query;
  b.descriptors = train;
  a.keypoints.resize(60);
  b.keypoints.resize(80);
  const std::vector<Match> m = match_brute_force(a, b, MatchOptions());
  ASSERT_EQ(m.size(), 60u);
  for (const Match& x : m) {
    EXPECT_EQ(x.train, truth[static_cast<std::size_t>(x.query)]);
    EXPECT_NEAR(x.distance, cv::norm(query.row(x.query), train.row(x.train)), 1e-4);
  }
}

TEST(Matcher, RatioTestDropsAmbiguousMatches) {
  // Query 0 has two train rows at distances 10 and 12 (ambiguous); query 1 has 10 vs ~128.
  std::mt19937_64 rng(3);
  const cv::Mat base = random_binary(2, 9);
  cv::Mat train(3, 32, CV_8UC1);
  flip_bits(base.row(0), 10, &rng).copyTo(train.row(0));
  flip_bits(base.row(0), 12, &rng).copyTo(train.row(1));
  flip_bits(base.row(1), 10, &rng).copyTo(train.row(2));
  const FeatureSet q = binary_set(base), t = binary_set(train);

  MatchOptions no_ratio;
  no_ratio.ratio = 0.0;
  no_ratio.cross_check = false;
  EXPECT_EQ(match_brute_force(q, t, no_ratio).size(), 2u);
  MatchOptions ratio;
  ratio.ratio = 0.8;  // 10 < 0.8 * 12 fails
  ratio.cross_check = false;
  const std::vector<Match> m = match_brute_force(q, t, ratio);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].query, 1);
  EXPECT_EQ(m[0].train, 2);
}

TEST(Matcher, CrossCheckKeepsMutualNearestNeighbours) {
  // Queries 0 and 1 are both closest to train 0, which prefers query 0.
  std::mt19937_64 rng(5);
  const cv::Mat base = random_binary(1, 11);
  cv::Mat queries(2, 32, CV_8UC1);
  flip_bits(base, 5, &rng).copyTo(queries.row(0));
  flip_bits(base, 30, &rng).copyTo(queries.row(1));
  const FeatureSet q = binary_set(queries), t = binary_set(base);
  MatchOptions plain;
  plain.ratio = 0.0;
  plain.cross_check = false;
  EXPECT_EQ(match_brute_force(q, t, plain).size(), 2u);
  MatchOptions cross = plain;
  cross.cross_check = true;
  const std::vector<Match> m = match_brute_force(q, t, cross);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].query, 0);
}

TEST(Matcher, WindowSearchLooksOnlyInsideTheWindow) {
  const PlantedPair p = planted(30, 0, 15, 21);
  FeatureSet train = p.train;
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<float> pos(20.0f, 600.0f);
  for (Keypoint& kp : train.keypoints) {
    kp.uv = Eigen::Vector2f(pos(rng), pos(rng) * 0.7f);
    kp.octave = static_cast<int>(rng() % 3);
  }
  train.image_width = 640;
  train.image_height = 480;
  std::vector<WindowQuery> windows(30);
  for (int i = 0; i < 30; ++i) {
    const Keypoint& truth =
        train.keypoints[static_cast<std::size_t>(p.truth[static_cast<std::size_t>(i)])];
    windows[static_cast<std::size_t>(i)].predicted_uv = truth.uv + Eigen::Vector2f(3.0f, -2.0f);
    windows[static_cast<std::size_t>(i)].radius = 5.0f;
  }
  WindowMatchOptions options;
  std::vector<Match> m =
      match_in_windows(DescriptorKind::kBinary256, p.query.descriptors, windows, train, options);
  ASSERT_EQ(m.size(), 30u);
  for (const Match& x : m) EXPECT_EQ(x.train, p.truth[static_cast<std::size_t>(x.query)]);

  // Same answer through a front-end and a prebuilt grid.
  const KeypointGrid grid(train.keypoints, 640, 480);
  const OrbFrontend orb;
  const std::vector<Match> m2 =
      orb.match_in_windows(p.query.descriptors, windows, train, options, &grid);
  ASSERT_EQ(m2.size(), m.size());
  for (std::size_t i = 0; i < m.size(); ++i) EXPECT_EQ(m2[i].train, m[i].train);

  // Windows that miss the true keypoint (radius 3 around a point 3.6 px away) find nothing
  // better than a random descriptor at ~128 bits, which max_distance rejects.
  for (WindowQuery& w : windows) w.radius = 3.0f;
  options.max_distance = 60.0;
  for (const Match& x :
       match_in_windows(DescriptorKind::kBinary256, p.query.descriptors, windows, train, options)) {
    EXPECT_EQ(x.train, p.truth[static_cast<std::size_t>(x.query)]);
  }
  // Octave limits exclude the true keypoint.
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const int octave = train.keypoints[static_cast<std::size_t>(p.truth[i])].octave;
    windows[i].radius = 5.0f;
    windows[i].min_octave = octave + 1;
    windows[i].max_octave = octave + 5;
  }
  for (const Match& x :
       match_in_windows(DescriptorKind::kBinary256, p.query.descriptors, windows, train, options)) {
    EXPECT_NE(x.train, p.truth[static_cast<std::size_t>(x.query)]);
  }

  EXPECT_THROW(match_in_windows(DescriptorKind::kBinary256, p.query.descriptors.rowRange(0, 5),
                                windows, train, options),
               Error);
  EXPECT_THROW(
      match_in_windows(DescriptorKind::kFloat, p.query.descriptors, windows, train, options),
      Error);
  const KeypointGrid wrong_grid(std::vector<Keypoint>(3), 640, 480);
  EXPECT_THROW(match_in_windows(DescriptorKind::kBinary256, p.query.descriptors, windows, train,
                                options, &wrong_grid),
               Error);
}

TEST(Matcher, WindowSearchGivesEachTrainKeypointToTheClosestQuery) {
  std::mt19937_64 rng(31);
  const cv::Mat base = random_binary(1, 41);
  cv::Mat queries(2, 32, CV_8UC1);
  flip_bits(base, 25, &rng).copyTo(queries.row(0));
  flip_bits(base, 8, &rng).copyTo(queries.row(1));
  FeatureSet train = binary_set(base);
  std::vector<WindowQuery> windows(2);
  windows[0].predicted_uv = windows[1].predicted_uv = train.keypoints[0].uv;
  WindowMatchOptions options;
  std::vector<Match> m =
      match_in_windows(DescriptorKind::kBinary256, queries, windows, train, options);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].query, 1);
  EXPECT_EQ(m[0].distance, 8.0f);
  options.unique_train = false;
  EXPECT_EQ(match_in_windows(DescriptorKind::kBinary256, queries, windows, train, options).size(),
            2u);
}

TEST(Matcher, OrientationFilterKeepsTheDominantRotation) {
  // 40 matches rotated by ~30 deg, 3 at ~200 deg, 5 at ~100 deg.
  FeatureSet a, b;
  std::vector<Match> matches;
  auto add = [&](float angle_a, float delta) {
    Keypoint ka, kb;
    ka.angle = angle_a;
    kb.angle = std::fmod(angle_a + delta + 360.0f, 360.0f);
    a.keypoints.push_back(ka);
    b.keypoints.push_back(kb);
    const int i = static_cast<int>(a.keypoints.size()) - 1;
    matches.push_back({i, i, 0.0f});
  };
  for (int i = 0; i < 40; ++i) add(9.0f * i, 31.0f + 0.1f * (i % 5));
  for (int i = 0; i < 3; ++i) add(50.0f * i, 200.0f);
  for (int i = 0; i < 5; ++i) add(7.0f * i + 300.0f, 100.0f);
  const std::vector<Match> kept = filter_by_orientation(a, b, matches, 30);
  // The 30-deg bin (40) and the 100-deg bin (5 >= 40/10) survive; the 200-deg bin (3) does not.
  EXPECT_EQ(kept.size(), 45u);
  for (const Match& m : kept) EXPECT_FALSE(m.query >= 40 && m.query < 43);
  // No angles at all: nothing to check, nothing dropped.
  for (Keypoint& kp : a.keypoints) kp.angle = -1.0f;
  EXPECT_EQ(filter_by_orientation(a, b, matches, 30).size(), matches.size());
  EXPECT_THROW(filter_by_orientation(a, b, matches, 0), Error);
}

}  // namespace
}  // namespace geoflow
