// A bag-of-words vocabulary tree for 256-bit binary descriptors (DBoW2's model, written here
// because DBoW2/DBoW3 are not packaged): descriptor -> word by greedy Hamming descent.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "features/feature_types.h"
#include "features/orb/bow_vector.h"
#include "features/orb/vocabulary_descriptor.h"

namespace geoflow {

// One node of the tree. Node 0 is the root (no descriptor, never a leaf); every other node's
// parent has a smaller id. Leaves are the words, numbered in node-id order (DBoW2's rule, so
// word ids of a loaded ORBvoc.txt match ORB-SLAM's).
struct VocabularyNode {
  uint32_t parent = 0;
  bool is_leaf = false;
  BinaryDescriptor descriptor;
  // The word's weight (idf for TF-IDF); DBoW2 files carry one per node, 0 for inner nodes.
  double weight = 0.0;
};

// The direct index level ORB-SLAM uses: nodes 4 levels above the leaves of a 6-level tree.
constexpr int kDefaultDirectIndexLevelsUp = 4;

class Vocabulary {
 public:
  static constexpr uint32_t kNoWord = std::numeric_limits<uint32_t>::max();

  // An empty vocabulary (transform throws).
  Vocabulary() = default;
  // nodes[0] is the root. Throws Error unless branching in [2, 1000], levels in [1, 32], every
  // node's parent precedes it and is an inner node, every inner node has 1..branching children
  // and the depth is at most `levels`, and there is at least one word.
  Vocabulary(int branching, int levels, BowWeighting weighting, BowScoring scoring,
             std::vector<VocabularyNode> nodes);

  bool empty() const { return word_nodes_.empty(); }
  int branching() const { return branching_; }
  // L: the depth the tree was built for (leaves are at most this many levels below the root).
  int levels() const { return levels_; }
  BowWeighting weighting() const { return weighting_; }
  BowScoring scoring() const { return scoring_; }

  std::size_t num_nodes() const { return nodes_.size(); }  // including the root
  std::size_t num_words() const { return word_nodes_.size(); }
  const VocabularyNode& node(uint32_t id) const { return nodes_.at(id); }
  const std::vector<VocabularyNode>& nodes() const { return nodes_; }
  // Level of a node: 0 for the root, 1 for its children, ...
  int node_level(uint32_t id) const { return node_levels_.at(id); }
  uint32_t word_node(uint32_t word) const { return word_nodes_.at(word); }
  // kNoWord for an inner node.
  uint32_t node_word(uint32_t id) const { return node_words_.at(id); }
  double word_weight(uint32_t word) const { return nodes_[word_nodes_.at(word)].weight; }
  // Children ids of a node, in id order (empty for a leaf).
  std::vector<uint32_t> children(uint32_t id) const;
  // Ancestor of a word's node `levels_up` levels higher (stops at the root).
  uint32_t ancestor(uint32_t node_id, int levels_up) const;
  // Mean leaf depth (DBoW2's "effective levels").
  double mean_word_depth() const;

  // Sets every word's weight (word-id order); throws Error on a size mismatch or a weight that
  // is negative or not finite.
  void set_word_weights(const std::vector<double>& weights);

  // The word of one descriptor: from the root, step to the child whose descriptor is nearest in
  // Hamming distance (the first one on ties) until a leaf. When direct_node is given it receives
  // the node passed at level `direct_level` (the root for direct_level <= 0, the leaf itself if
  // the leaf is shallower).
  uint32_t transform(const BinaryDescriptor& descriptor, int direct_level = 0,
                     uint32_t* direct_node = nullptr) const;

  // BoW vector of one image's descriptors (rows of a CV_8U N x 32 matrix; N may be 0): every
  // descriptor adds its word's weight (TF, TF-IDF) or sets it once (IDF, binary); words of
  // weight 0 are stop words and are skipped; then the vector is normalised for the scoring
  // (L1 for L1). When direct is given it receives, per node `levels_up` levels above the
  // deepest level (level L - levels_up), the indices of the rows that passed through it.
  // Throws Error for an empty vocabulary or descriptors of another type or width.
  void transform(const cv::Mat& descriptors, BowVector* bow, BowFeatureIndex* direct = nullptr,
                 int levels_up = kDefaultDirectIndexLevelsUp) const;
  void transform(const std::vector<BinaryDescriptor>& descriptors, BowVector* bow,
                 BowFeatureIndex* direct = nullptr,
                 int levels_up = kDefaultDirectIndexLevelsUp) const;

  // Fills features->global.bow and .bow_features from a binary FeatureSet (throws Error for a
  // float one).
  void transform(FeatureSet* features, int levels_up = kDefaultDirectIndexLevelsUp) const;

  // Score with this vocabulary's scoring (see bow_score).
  double score(const BowVector& a, const BowVector& b) const { return bow_score(scoring_, a, b); }

 private:
  void build_index();

  int branching_ = 0;
  int levels_ = 0;
  BowWeighting weighting_ = BowWeighting::kTfIdf;
  BowScoring scoring_ = BowScoring::kL1;
  std::vector<VocabularyNode> nodes_;
  std::vector<uint8_t> node_levels_;
  std::vector<uint32_t> node_words_;
  std::vector<uint32_t> word_nodes_;
  // Children of node i: child_count_[i] of them from child_first_[i]. When every parent's
  // children are consecutive ids (the usual layout) these are node ids and the descent reads
  // the nodes directly; otherwise they index child_ids_ and child_descriptors_ (a contiguous
  // copy of the children's descriptors).
  std::vector<uint32_t> child_first_;
  std::vector<uint16_t> child_count_;
  std::vector<uint32_t> child_ids_;
  std::vector<BinaryDescriptor> child_descriptors_;
};

}  // namespace geoflow
