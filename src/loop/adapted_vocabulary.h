// A vocabulary adapted to the run: trained on the map's own keyframe descriptors (one training
// image per keyframe camera) at doubling keyframe counts, with the depth chosen from the count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "features/orb/vocabulary.h"
#include "features/orb/vocabulary_training.h"
#include "loop/place_database.h"
#include "loop/vocabulary_adaptation.h"
#include "map/keyframe.h"
#include "map/map.h"

namespace geoflow {

struct VocabularyAdaptationOptions {
  int branching = 10;  // k
  // Depth rule: the deepest L in [min_levels, max_levels] whose k^L words get at least this
  // many training descriptors each on average (k^L <= descriptors / descriptors_per_word). A
  // k10 L5 tree on ~50k descriptors would leave most leaves with a single descriptor.
  double descriptors_per_word = 8.0;
  int min_levels = 2;
  int max_levels = 6;
  // First retraining at this many keyframes, then at every doubling (16, 32, 64, ...).
  std::size_t min_keyframes = 16;
  int max_iterations = 30;  // k-medians rounds per split
  uint64_t seed = 1;
  int threads = 1;  // training threads (the result does not depend on it)
};

// The depth the rule above gives for `descriptors` training descriptors.
int adapted_vocabulary_levels(std::size_t descriptors, const VocabularyAdaptationOptions& options);

// Whether a map with `keyframes` keyframes is due a retraining: min_keyframes * 2^j, j >= 0.
bool is_adaptation_point(std::size_t keyframes, const VocabularyAdaptationOptions& options);

// The training images of keyframes: every camera's binary descriptors (cameras without
// features are left out).
std::vector<std::vector<BinaryDescriptor>> keyframe_training_images(const std::vector<const KeyFrame*>& keyframes);
// Descriptors over all the training images.
std::size_t descriptor_count(const std::vector<std::vector<BinaryDescriptor>>& images);

// Good keyframes of a map, by id.
std::vector<const KeyFrame*> good_keyframes(const Map& map);

// Trains a vocabulary on these images with the depth rule, keeping `reference`'s weighting and
// scoring (TF-IDF / L1 for geoflow's own). Throws Error when there are no descriptors.
Vocabulary train_adapted_vocabulary(const std::vector<std::vector<BinaryDescriptor>>& images,
                                    const Vocabulary& reference, const VocabularyAdaptationOptions& options);

// After a vocabulary swap: recomputes every good keyframe's place descriptors (per camera and
// unified) with `vocabulary` and rebuilds `database` from the keyframes it held that are still
// good. Returns how many keyframes it holds then. The caller holds the map's update mutex.
std::size_t reindex_place_database(Map* map, const Vocabulary& vocabulary, int levels_up, PlaceDatabase* database);

// `base`'s tree with its word weights re-estimated on these images (IDF ln(N / N_i)).
Vocabulary reweighted_vocabulary(const Vocabulary& base, const std::vector<std::vector<BinaryDescriptor>>& images);

}  // namespace geoflow
