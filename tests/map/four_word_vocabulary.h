// A tiny valid vocabulary for tests of what stores or chooses vocabularies (maps, the app's
// lookup): root -> {1, 2}; 1 -> {3, 4}; 2 -> {5, 6}, four words of weight `weight`.
#pragma once

#include <memory>
#include <vector>

#include "features/orb/vocabulary.h"

namespace geoflow::test {

// Vocabularies of different weights differ (in identity too); equal weights give equal ones.
inline std::shared_ptr<const Vocabulary> four_word_vocabulary(double weight = 1.0) {
  std::vector<VocabularyNode> nodes(7);
  auto set = [&](int id, uint32_t parent, bool leaf, uint64_t w0) {
    nodes[id].parent = parent;
    nodes[id].is_leaf = leaf;
    nodes[id].descriptor.words = {w0, 0, 0, 0};
    nodes[id].weight = leaf ? weight : 0.0;
  };
  set(1, 0, false, 0);
  set(2, 0, false, ~uint64_t{0});
  set(3, 1, true, 0);
  set(4, 1, true, 0xffff);
  set(5, 2, true, ~uint64_t{0});
  set(6, 2, true, 0xffff0000ffff0000ull);
  return std::make_shared<const Vocabulary>(2, 2, BowWeighting::kTfIdf, BowScoring::kL1, nodes);
}

}  // namespace geoflow::test
