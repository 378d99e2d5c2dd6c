// Vocabulary tree: descent (transform) to words and direct-index nodes, BoW vectors for every
// weighting, node layouts, and rejection of invalid trees.
#include "features/orb/vocabulary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "common/error.h"

namespace geoflow {
namespace {

BinaryDescriptor random_descriptor(std::mt19937_64& rng) {
  BinaryDescriptor d;
  for (auto& w : d.words) w = rng();
  return d;
}

// root -> {1, 2}; 1 -> {3, 4}; 2 -> {5, 6}; leaves 3..6 are words 0..3.
Vocabulary tiny_vocabulary(BowWeighting weighting = BowWeighting::kTfIdf,
                           BowScoring scoring = BowScoring::kL1) {
  std::vector<VocabularyNode> nodes(7);
  auto set = [&](int id, uint32_t parent, bool leaf, uint64_t w0, uint64_t w1, double weight) {
    nodes[id].parent = parent;
    nodes[id].is_leaf = leaf;
    nodes[id].descriptor.words = {w0, w1, 0, 0};
    nodes[id].weight = weight;
  };
  set(1, 0, false, 0, 0, 0.0);
  set(2, 0, false, ~uint64_t{0}, ~uint64_t{0}, 0.0);
  set(3, 1, true, 0, 0, 1.0);
  set(4, 1, true, 0xffff, 0, 2.0);
  set(5, 2, true, ~uint64_t{0}, ~uint64_t{0}, 0.5);
  set(6, 2, true, ~uint64_t{0}, 0, 0.0);  // a stop word
  return Vocabulary(2, 2, weighting, scoring, nodes);
}

TEST(Vocabulary, TransformKnownAnswer) {
  const Vocabulary voc = tiny_vocabulary();
  EXPECT_EQ(voc.num_words(), 4u);
  EXPECT_EQ(voc.word_node(0), 3u);
  EXPECT_EQ(voc.node_word(2), Vocabulary::kNoWord);
  EXPECT_EQ(voc.children(1), (std::vector<uint32_t>{3, 4}));
  EXPECT_EQ(voc.ancestor(5, 1), 2u);
  EXPECT_EQ(voc.ancestor(5, 9), 0u);
  EXPECT_DOUBLE_EQ(voc.mean_word_depth(), 2.0);
  BinaryDescriptor near3, near4, near5, near6;
  near3.words = {1, 0, 0, 0};
  near4.words = {0xfff0, 0, 0, 0};
  near5.words = {~uint64_t{0}, ~uint64_t{0}, 1, 0};
  near6.words = {~uint64_t{0}, 3, 0, 0};
  uint32_t level1 = 99;
  EXPECT_EQ(voc.transform(near3, 1, &level1), 0u);
  EXPECT_EQ(level1, 1u);
  EXPECT_EQ(voc.transform(near4), 1u);
  EXPECT_EQ(voc.transform(near5, 1, &level1), 2u);
  EXPECT_EQ(level1, 2u);
  EXPECT_EQ(voc.transform(near6), 3u);
  // Rows: 3, 4, 4, 5, 6.  TF-IDF: w0 1, w1 2*2 = 4, w2 0.5, w3 stop -> sum 5.5.
  const std::vector<BinaryDescriptor> rows = {near3, near4, near4, near5, near6};
  BowVector bow;
  BowFeatureIndex direct;
  voc.transform(rows, &bow, &direct, 1);
  ASSERT_EQ(bow.size(), 3u);
  EXPECT_NEAR(bow.at(0), 1.0 / 5.5, 1e-15);
  EXPECT_NEAR(bow.at(1), 4.0 / 5.5, 1e-15);
  EXPECT_NEAR(bow.at(2), 0.5 / 5.5, 1e-15);
  ASSERT_EQ(direct.size(), 2u);
  EXPECT_EQ(direct.at(1), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(direct.at(2), (std::vector<int>{3}));
  // Levels up 0: the direct index is keyed by the leaves.
  voc.transform(rows, &bow, &direct, 0);
  EXPECT_EQ(direct.size(), 3u);
  EXPECT_EQ(direct.at(4), (std::vector<int>{1, 2}));
  // Binary weighting: each word once with its weight, then L1.  w0 1, w1 2, w2 0.5 -> 3.5.
  const Vocabulary binary = tiny_vocabulary(BowWeighting::kBinary);
  binary.transform(rows, &bow);
  EXPECT_NEAR(bow.at(1), 2.0 / 3.5, 1e-15);
  // L2 scoring normalises to unit L2 length.
  const Vocabulary l2 = tiny_vocabulary(BowWeighting::kTfIdf, BowScoring::kL2);
  l2.transform(rows, &bow);
  double norm = 0.0;
  for (const auto& e : bow) norm += e.second * e.second;
  EXPECT_NEAR(norm, 1.0, 1e-12);
  // The cv::Mat and FeatureSet entry points agree with the vector one.
  FeatureSet features;
  features.descriptors = binary_descriptors_to_mat(rows);
  features.keypoints.resize(rows.size());
  voc.transform(&features, 1);
  voc.transform(rows, &bow, &direct, 1);
  EXPECT_EQ(features.global.bow, bow);
  EXPECT_EQ(features.global.bow_features, direct);
  features.kind = DescriptorKind::kFloat;
  EXPECT_THROW(voc.transform(&features), Error);
  EXPECT_THROW(voc.transform(cv::Mat(2, 31, CV_8U), &bow), Error);
  voc.transform(cv::Mat(), &bow, &direct);
  EXPECT_TRUE(bow.empty());
  EXPECT_TRUE(direct.empty());
  EXPECT_THROW(Vocabulary().transform(near3), Error);
}

// The same tree stored breadth-first (each parent's children consecutive) and in depth-first
// preorder (a node's subtree right after it: children of one parent are not consecutive) must
// give the same words, direct-index nodes and children.
TEST(Vocabulary, DescentIsTheSameForAnyNodeOrder) {
  std::mt19937_64 rng(51);
  const int k = 3, levels = 3;
  // Breadth-first complete tree.
  std::vector<VocabularyNode> bfs(1);
  std::size_t begin = 0, end = 1;
  for (int level = 1; level <= levels; ++level) {
    for (std::size_t parent = begin; parent < end; ++parent) {
      for (int c = 0; c < k; ++c) {
        VocabularyNode node;
        node.parent = static_cast<uint32_t>(parent);
        node.is_leaf = level == levels;
        node.descriptor = random_descriptor(rng);
        node.weight = node.is_leaf ? 1.0 + static_cast<double>(bfs.size()) : 0.0;
        bfs.push_back(node);
      }
    }
    begin = end;
    end = bfs.size();
  }
  const Vocabulary a(k, levels, BowWeighting::kTfIdf, BowScoring::kL1, bfs);
  // Preorder renumbering.
  std::vector<uint32_t> new_id(bfs.size(), 0);
  std::vector<VocabularyNode> pre(1);
  std::vector<uint32_t> stack;
  for (int c = k; c >= 1; --c) stack.push_back(static_cast<uint32_t>(c));
  while (!stack.empty()) {
    const uint32_t old = stack.back();
    stack.pop_back();
    new_id[old] = static_cast<uint32_t>(pre.size());
    VocabularyNode node = bfs[old];
    node.parent = new_id[bfs[old].parent];
    pre.push_back(node);
    const std::vector<uint32_t> kids = a.children(old);
    for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back(*it);
  }
  const Vocabulary b(k, levels, BowWeighting::kTfIdf, BowScoring::kL1, pre);
  ASSERT_EQ(b.num_words(), a.num_words());
  EXPECT_EQ(b.children(new_id[1]).size(), 3u);
  EXPECT_EQ(b.children(0), (std::vector<uint32_t>{new_id[1], new_id[2], new_id[3]}));
  for (int i = 0; i < 300; ++i) {
    const BinaryDescriptor d = random_descriptor(rng);
    uint32_t na = 0, nb = 0;
    const uint32_t wa = a.transform(d, 1, &na);
    const uint32_t wb = b.transform(d, 1, &nb);
    EXPECT_EQ(a.node(a.word_node(wa)).descriptor, b.node(b.word_node(wb)).descriptor);
    EXPECT_EQ(a.word_weight(wa), b.word_weight(wb));
    EXPECT_EQ(new_id[na], nb);
  }
}

TEST(Vocabulary, RejectsInvalidTrees) {
  std::vector<VocabularyNode> good(3);
  good[1].is_leaf = true;
  good[2].is_leaf = true;
  EXPECT_NO_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, good));
  EXPECT_THROW(Vocabulary(1, 1, BowWeighting::kTfIdf, BowScoring::kL1, good), Error);
  EXPECT_THROW(Vocabulary(2, 0, BowWeighting::kTfIdf, BowScoring::kL1, good), Error);
  EXPECT_THROW(Vocabulary(2, 1, static_cast<BowWeighting>(4), BowScoring::kL1, good), Error);
  EXPECT_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, static_cast<BowScoring>(6), good), Error);
  EXPECT_THROW(
      Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, std::vector<VocabularyNode>(1)),
      Error);
  auto bad = good;
  bad[1].parent = 2;  // parent after the node
  EXPECT_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, bad), Error);
  bad = good;
  bad[2].parent = 1;  // a leaf as parent
  EXPECT_THROW(Vocabulary(2, 2, BowWeighting::kTfIdf, BowScoring::kL1, bad), Error);
  bad = good;
  bad[1].is_leaf = false;  // inner node without children
  EXPECT_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, bad), Error);
  bad = good;
  bad[1].is_leaf = false;
  bad[2].parent = 1;  // depth 2 > L = 1
  EXPECT_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, bad), Error);
  bad = good;
  bad.push_back(good[1]);  // three children with k = 2
  EXPECT_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, bad), Error);
  bad = good;
  bad[1].weight = std::nan("");
  EXPECT_THROW(Vocabulary(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, bad), Error);
  Vocabulary v(2, 1, BowWeighting::kTfIdf, BowScoring::kL1, good);
  EXPECT_THROW(v.set_word_weights({1.0}), Error);
  EXPECT_THROW(v.set_word_weights({1.0, -1.0}), Error);
  v.set_word_weights({0.25, 3.0});
  EXPECT_EQ(v.word_weight(1), 3.0);
}

}  // namespace
}  // namespace geoflow
