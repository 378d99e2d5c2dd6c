#include "features/orb/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "common/error.h"

namespace geoflow {

Vocabulary::Vocabulary(int branching, int levels, BowWeighting weighting, BowScoring scoring,
                       std::vector<VocabularyNode> nodes)
    : branching_(branching),
      levels_(levels),
      weighting_(weighting),
      scoring_(scoring),
      nodes_(std::move(nodes)) {
  if (branching < 2 || branching > 1000) {
    throw Error("vocabulary: branching factor k = " + std::to_string(branching) +
                " is outside [2, 1000]");
  }
  if (levels < 1 || levels > 32) {
    throw Error("vocabulary: depth L = " + std::to_string(levels) + " is outside [1, 32]");
  }
  const int w = static_cast<int>(weighting);
  const int s = static_cast<int>(scoring);
  if (w < 0 || w > 3)
    throw Error("vocabulary: unknown weighting type " + std::to_string(w) + " (DBoW2 has 0..3)");
  if (s < 0 || s > 5)
    throw Error("vocabulary: unknown scoring type " + std::to_string(s) + " (DBoW2 has 0..5)");
  if (nodes_.size() < 2) throw Error("vocabulary: no nodes below the root");
  if (nodes_.size() > std::numeric_limits<uint32_t>::max() / 2)
    throw Error("vocabulary: too many nodes");
  build_index();
}

void Vocabulary::build_index() {
  const std::size_t n = nodes_.size();
  nodes_[0].parent = 0;
  nodes_[0].is_leaf = false;
  node_levels_.assign(n, 0);
  node_words_.assign(n, kNoWord);
  word_nodes_.clear();
  child_count_.assign(n, 0);
  child_first_.assign(n, 0);
  // Children stored as one run of consecutive ids per parent (DBoW2's and our training's
  // layout, breadth- or depth-first) need no index of their own.
  bool contiguous = true;
  for (std::size_t i = 1; i < n; ++i) {
    const VocabularyNode& node = nodes_[i];
    if (node.parent >= i) {
      throw Error("vocabulary: node " + std::to_string(i) + " has parent " +
                  std::to_string(node.parent) + ", which does not come before it");
    }
    if (nodes_[node.parent].is_leaf) {
      throw Error("vocabulary: node " + std::to_string(i) + " has the leaf " +
                  std::to_string(node.parent) + " as its parent");
    }
    if (!std::isfinite(node.weight))
      throw Error("vocabulary: node " + std::to_string(i) + " has a non-finite weight");
    node_levels_[i] = static_cast<uint8_t>(node_levels_[node.parent] + 1);
    if (node_levels_[i] > levels_) {
      throw Error("vocabulary: node " + std::to_string(i) + " is at level " +
                  std::to_string(node_levels_[i]) + ", deeper than L = " + std::to_string(levels_));
    }
    uint16_t& count = child_count_[node.parent];
    if (count == 0) {
      child_first_[node.parent] = static_cast<uint32_t>(i);
    } else if (nodes_[i - 1].parent != node.parent) {
      contiguous = false;  // a second run of children of the same parent
    }
    if (++count > branching_) {
      throw Error("vocabulary: node " + std::to_string(node.parent) +
                  " has more than k = " + std::to_string(branching_) + " children");
    }
    if (node.is_leaf) {
      node_words_[i] = static_cast<uint32_t>(word_nodes_.size());
      word_nodes_.push_back(static_cast<uint32_t>(i));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!nodes_[i].is_leaf && child_count_[i] == 0) {
      throw Error("vocabulary: inner node " + std::to_string(i) + " has no children");
    }
  }
  child_ids_.clear();
  child_descriptors_.clear();
  if (!contiguous) {
    // Compressed rows: child_first_ indexes child_ids_ / child_descriptors_.
    uint32_t slot = 0;
    for (std::size_t i = 0; i < n; ++i) {
      child_first_[i] = slot;
      slot += child_count_[i];
    }
    child_ids_.assign(n - 1, 0);
    child_descriptors_.assign(n - 1, BinaryDescriptor());
    std::vector<uint32_t> fill(child_first_);
    for (std::size_t i = 1; i < n; ++i) {
      const uint32_t at = fill[nodes_[i].parent]++;
      child_ids_[at] = static_cast<uint32_t>(i);
      child_descriptors_[at] = nodes_[i].descriptor;
    }
  }
}

std::vector<uint32_t> Vocabulary::children(uint32_t id) const {
  if (id >= nodes_.size())
    throw Error("vocabulary: node id " + std::to_string(id) + " out of range");
  std::vector<uint32_t> out;
  for (uint32_t c = child_first_[id]; c < child_first_[id] + child_count_[id]; ++c) {
    out.push_back(child_ids_.empty() ? c : child_ids_[c]);
  }
  return out;
}

uint32_t Vocabulary::ancestor(uint32_t node_id, int levels_up) const {
  uint32_t id = node_id;
  for (int i = 0; i < levels_up && id != 0; ++i) id = nodes_.at(id).parent;
  return id;
}

double Vocabulary::mean_word_depth() const {
  if (word_nodes_.empty()) return 0.0;
  double sum = 0.0;
  for (uint32_t id : word_nodes_) sum += node_levels_[id];
  return sum / static_cast<double>(word_nodes_.size());
}

void Vocabulary::set_word_weights(const std::vector<double>& weights) {
  if (weights.size() != word_nodes_.size()) {
    throw Error("vocabulary: " + std::to_string(weights.size()) + " weights for " +
                std::to_string(word_nodes_.size()) + " words");
  }
  for (std::size_t w = 0; w < weights.size(); ++w) {
    if (!std::isfinite(weights[w]) || weights[w] < 0.0) {
      throw Error("vocabulary: weight of word " + std::to_string(w) + " is negative or not finite");
    }
  }
  for (std::size_t w = 0; w < weights.size(); ++w) nodes_[word_nodes_[w]].weight = weights[w];
}

GEOFLOW_POPCNT_MEMBER_CLONES
uint32_t Vocabulary::transform(const BinaryDescriptor& descriptor, int direct_level,
                               uint32_t* direct_node) const {
  if (empty()) throw Error("vocabulary: transform on an empty vocabulary");
  uint32_t id = 0;
  int level = 0;
  if (direct_node) *direct_node = 0;
  const bool by_id = child_ids_.empty();
  while (!nodes_[id].is_leaf) {
    const uint32_t begin = child_first_[id];
    const uint32_t end = begin + child_count_[id];
    uint32_t best = begin;
    int best_distance = std::numeric_limits<int>::max();
    if (by_id) {
      for (uint32_t c = begin; c < end; ++c) {
        const int d = hamming_distance(descriptor, nodes_[c].descriptor);
        if (d < best_distance) {
          best_distance = d;
          best = c;
        }
      }
      id = best;
    } else {
      for (uint32_t c = begin; c < end; ++c) {
        const int d = hamming_distance(descriptor, child_descriptors_[c]);
        if (d < best_distance) {
          best_distance = d;
          best = c;
        }
      }
      id = child_ids_[best];
    }
    ++level;
    if (direct_node && level <= direct_level) *direct_node = id;
  }
  return node_words_[id];
}

void Vocabulary::transform(const std::vector<BinaryDescriptor>& descriptors, BowVector* bow,
                           BowFeatureIndex* direct, int levels_up) const {
  if (empty()) throw Error("vocabulary: transform on an empty vocabulary");
  bow->clear();
  if (direct) direct->clear();
  const int direct_level = levels_ - levels_up;
  const bool accumulate = weighting_ == BowWeighting::kTf || weighting_ == BowWeighting::kTfIdf;
  // Sorting (word, row) pairs and building the maps in order is several times faster than
  // inserting into them row by row.
  std::vector<std::pair<uint32_t, uint32_t>> words;        // (word, row)
  std::vector<std::pair<uint32_t, uint32_t>> direct_rows;  // (node, row)
  words.reserve(descriptors.size());
  if (direct) direct_rows.reserve(descriptors.size());
  for (std::size_t r = 0; r < descriptors.size(); ++r) {
    uint32_t node = 0;
    const uint32_t word = transform(descriptors[r], direct_level, direct ? &node : nullptr);
    if (!(nodes_[word_nodes_[word]].weight > 0.0)) continue;  // stop word
    words.emplace_back(word, static_cast<uint32_t>(r));
    if (direct) direct_rows.emplace_back(node, static_cast<uint32_t>(r));
  }
  std::sort(words.begin(), words.end());
  for (std::size_t i = 0; i < words.size();) {
    const uint32_t word = words[i].first;
    std::size_t j = i;
    while (j < words.size() && words[j].first == word) ++j;
    const double weight = nodes_[word_nodes_[word]].weight;
    bow->emplace_hint(bow->end(), word, accumulate ? weight * static_cast<double>(j - i) : weight);
    i = j;
  }
  const int norm = bow_scoring_norm(scoring_);
  if (norm == 0) {
    // DBoW2 divides by the number of distinct words when the scoring does not normalise.
    if (accumulate && !bow->empty()) {
      const double n = static_cast<double>(bow->size());
      for (auto& entry : *bow) entry.second /= n;
    }
  } else {
    normalize_bow(bow, norm);
  }
  if (direct) {
    std::sort(direct_rows.begin(), direct_rows.end());
    for (std::size_t i = 0; i < direct_rows.size();) {
      const uint32_t node = direct_rows[i].first;
      std::vector<int> rows;
      std::size_t j = i;
      for (; j < direct_rows.size() && direct_rows[j].first == node; ++j)
        rows.push_back(static_cast<int>(direct_rows[j].second));
      direct->emplace_hint(direct->end(), node, std::move(rows));
      i = j;
    }
  }
}

void Vocabulary::transform(const cv::Mat& descriptors, BowVector* bow, BowFeatureIndex* direct,
                           int levels_up) const {
  transform(binary_descriptors_from_mat(descriptors), bow, direct, levels_up);
}

void Vocabulary::transform(FeatureSet* features, int levels_up) const {
  if (features->kind != DescriptorKind::kBinary256) {
    throw Error("vocabulary: a binary vocabulary cannot transform float descriptors");
  }
  if (!features->descriptors.empty() &&
      static_cast<std::size_t>(features->descriptors.rows) != features->keypoints.size()) {
    throw Error("vocabulary: feature set has " + std::to_string(features->keypoints.size()) +
                " keypoints but " + std::to_string(features->descriptors.rows) +
                " descriptor rows");
  }
  transform(features->descriptors, &features->global.bow, &features->global.bow_features,
            levels_up);
}

}  // namespace geoflow
