// The unified descriptor A({v_k}): known sums of sparse BoW vectors under L1 and L2 scoring,
// dense pooling, black cameras contributing nothing, and a keyframe transformed by a vocabulary.
#include "loop/unified_descriptor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <random>
#include <vector>

#include "common/error.h"
#include "features/orb/vocabulary_training.h"

#include "loop/random_descriptors.h"

namespace geoflow {
namespace {

GlobalDescriptor sparse(std::map<uint32_t, double> bow) {
  GlobalDescriptor d;
  d.bow = std::move(bow);
  return d;
}

Eigen::VectorXf dense_vector(std::initializer_list<float> values) {
  Eigen::VectorXf v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (float x : values) v[i++] = x;
  return v;
}

TEST(UnifiedDescriptor, SparseVectorsAddWordByWordThenL1Normalise) {
  const GlobalDescriptor a = sparse({{1, 0.5}, {2, 0.5}});
  const GlobalDescriptor b = sparse({{2, 0.25}, {3, 0.75}});
  const GlobalDescriptor u = unify_global_descriptors({a, b}, BowScoring::kL1);
  ASSERT_EQ(u.bow.size(), 3u);
  // Sum {1: 0.5, 2: 0.75, 3: 0.75}, L1 norm 2.
  EXPECT_DOUBLE_EQ(u.bow.at(1), 0.25);
  EXPECT_DOUBLE_EQ(u.bow.at(2), 0.375);
  EXPECT_DOUBLE_EQ(u.bow.at(3), 0.375);
  EXPECT_TRUE(u.bow_features.empty());
  EXPECT_FALSE(u.is_dense());
}

TEST(UnifiedDescriptor, L2ScoringRenormalisesWithL2) {
  const GlobalDescriptor a = sparse({{1, 0.5}, {2, 0.5}});
  const GlobalDescriptor b = sparse({{2, 0.25}, {3, 0.75}});
  const GlobalDescriptor u = unify_global_descriptors({a, b}, BowScoring::kL2);
  const double n = std::sqrt(0.25 + 0.5625 + 0.5625);
  EXPECT_NEAR(u.bow.at(1), 0.5 / n, 1e-15);
  EXPECT_NEAR(u.bow.at(2), 0.75 / n, 1e-15);
  EXPECT_NEAR(u.bow.at(3), 0.75 / n, 1e-15);
}

TEST(UnifiedDescriptor, BlackCameraContributesNothing) {
  const GlobalDescriptor a = sparse({{4, 0.2}, {7, 0.8}});
  const GlobalDescriptor b = sparse({{7, 0.5}, {9, 0.5}});
  const GlobalDescriptor black;
  const GlobalDescriptor two = unify_global_descriptors({a, b}, BowScoring::kL1);
  const GlobalDescriptor three = unify_global_descriptors({a, black, b}, BowScoring::kL1);
  EXPECT_EQ(two.bow, three.bow);
  // One camera alone: its own vector (already normalised).
  const GlobalDescriptor one = unify_global_descriptors({black, a, black}, BowScoring::kL1);
  EXPECT_EQ(one.bow.size(), 2u);
  EXPECT_DOUBLE_EQ(one.bow.at(4), 0.2);
  EXPECT_DOUBLE_EQ(one.bow.at(7), 0.8);
  // All black: empty.
  EXPECT_TRUE(unify_global_descriptors({black, black}, BowScoring::kL1).empty());
  EXPECT_TRUE(unify_global_descriptors(std::vector<GlobalDescriptor>{}, BowScoring::kL1).empty());
}

TEST(UnifiedDescriptor, DenseVectorsArePooledAndL2Normalised) {
  GlobalDescriptor a, b, black;
  a.dense = dense_vector({1.0f, 0.0f, 0.0f});
  b.dense = dense_vector({0.0f, 0.6f, 0.8f});
  const GlobalDescriptor u = unify_global_descriptors({a, black, b}, BowScoring::kL1);
  ASSERT_EQ(u.dense.size(), 3);
  const float n = std::sqrt(1.0f + 0.36f + 0.64f);
  EXPECT_NEAR(u.dense[0], 1.0f / n, 1e-6f);
  EXPECT_NEAR(u.dense[1], 0.6f / n, 1e-6f);
  EXPECT_NEAR(u.dense[2], 0.8f / n, 1e-6f);
  EXPECT_FALSE(u.is_sparse());
  // Mixed forms and lengths are refused.
  EXPECT_THROW(unify_global_descriptors({a, sparse({{1, 1.0}})}, BowScoring::kL1), Error);
  GlobalDescriptor c;
  c.dense = dense_vector({1.0f, 0.0f});
  EXPECT_THROW(unify_global_descriptors({a, c}, BowScoring::kL1), Error);
}

using test::random_descriptors;

FeatureSet feature_set(const cv::Mat& descriptors) {
  FeatureSet f;
  f.descriptors = descriptors;
  f.keypoints.resize(static_cast<std::size_t>(descriptors.rows));
  return f;
}

TEST(UnifiedDescriptor, KeyframeCamerasAreTransformedAndUnified) {
  std::mt19937_64 rng(3);
  std::vector<cv::Mat> training;
  for (int i = 0; i < 6; ++i) training.push_back(random_descriptors(60, &rng));
  VocabularyTrainingOptions vo;
  vo.branching = 4;
  vo.levels = 3;
  const Vocabulary vocabulary = train_vocabulary(training, vo).vocabulary;

  KeyFrame kf;
  kf.cameras.resize(3);
  kf.cameras[0].features = feature_set(training[0]);
  kf.cameras[1].features.clear();  // black camera
  kf.cameras[2].features = feature_set(training[3]);
  kf.cameras[1].features.global.bow[5] = 1.0;  // stale vector of a camera gone black
  compute_keyframe_descriptors(vocabulary, &kf, 1);

  BowVector v0, v2;
  BowFeatureIndex d0;
  vocabulary.transform(training[0], &v0, &d0, 1);
  vocabulary.transform(training[3], &v2);
  EXPECT_EQ(kf.cameras[0].features.global.bow, v0);
  EXPECT_EQ(kf.cameras[0].features.global.bow_features, d0);
  EXPECT_FALSE(d0.empty());
  EXPECT_TRUE(kf.cameras[1].features.global.empty());
  EXPECT_EQ(kf.cameras[2].features.global.bow, v2);
  // Known answer: the L1-normalised word-wise sum of v0 and v2.
  BowVector expected = v0;
  for (const auto& [w, x] : v2) expected[w] += x;
  normalize_bow(&expected, 1);
  ASSERT_EQ(kf.unified_descriptor.bow.size(), expected.size());
  for (const auto& [w, x] : expected) EXPECT_NEAR(kf.unified_descriptor.bow.at(w), x, 1e-12) << w;

  // A frame's cameras the same way.
  std::vector<FeatureSet> frame = {feature_set(training[0]), FeatureSet(), feature_set(training[3])};
  const GlobalDescriptor u = transform_and_unify(vocabulary, &frame, 1);
  EXPECT_EQ(u.bow, kf.unified_descriptor.bow);
  EXPECT_EQ(frame[0].global.bow_features, d0);
}

}  // namespace
}  // namespace geoflow
