// The record of one retraining of a vocabulary adapted to the run (loop.adapt_vocabulary): what
// it was trained on, the tree it gave and what it cost; kept in the loop statistics.
#pragma once

#include <cstddef>

namespace geoflow {

// One vocabulary retraining of a running system (LoopCloser::adapt_vocabulary_if_due).
struct VocabularyAdaptation {
  std::size_t keyframes = 0;    // good keyframes of the map it was trained on
  std::size_t descriptors = 0;  // training descriptors
  int levels = 0;
  std::size_t words = 0;
  double train_ms = 0.0;    // training, without the map lock
  double reindex_ms = 0.0;  // every keyframe's descriptors and the database, under the lock
};

}  // namespace geoflow
