// Training a vocabulary tree: hierarchical k-medians of the training images' binary
// descriptors (level by level, k-means++ seeded from an explicit seed) and IDF word weights.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "features/orb/vocabulary.h"

namespace geoflow {

struct VocabularyTrainingOptions {
  int branching = 10;  // k
  int levels = 6;      // L
  BowWeighting weighting = BowWeighting::kTfIdf;
  BowScoring scoring = BowScoring::kL1;
  int max_iterations = 30;  // k-medians rounds per split
  uint64_t seed = 1;
  // Worker threads for the splits of one level (0 = all hardware threads). The result does not
  // depend on it: every split draws from its own seed, derived from `seed` and its node id.
  int threads = 1;
  // Called after each level with (level done, nodes so far).
  std::function<void(int, std::size_t)> progress;
};

struct VocabularyTrainingResult {
  Vocabulary vocabulary;
  // Per training descriptor (images concatenated in order): the word its clustering put it in.
  // Vocabulary::transform of the same descriptor gives the same word.
  std::vector<uint32_t> training_words;
  std::size_t num_images = 0;
  std::size_t num_descriptors = 0;
  std::size_t splits = 0;              // k-medians runs
  std::size_t unconverged_splits = 0;  // stopped at max_iterations
};

// Builds the tree breadth-first: each node at level < L with more than one descriptor is split
// by binary_kmedians into at most k children (node ids level by level, a node's children
// contiguous); a node at level L, with one descriptor or with all descriptors equal becomes a
// word. Weights: TF-IDF and IDF ln(N / N_i) (N images, N_i of them with the word; words in every
// image get 0 and are stop words), TF and binary 1. Throws Error on bad options or when there
// are no descriptors.
VocabularyTrainingResult train_vocabulary(
    const std::vector<std::vector<BinaryDescriptor>>& images,
    const VocabularyTrainingOptions& options = VocabularyTrainingOptions());
// The same from per-image CV_8U N x 32 descriptor matrices.
VocabularyTrainingResult train_vocabulary(
    const std::vector<cv::Mat>& images,
    const VocabularyTrainingOptions& options = VocabularyTrainingOptions());

// IDF weights (word-id order) of a vocabulary for a set of images, by transforming every
// descriptor: ln(N / N_i); a word no image reaches gets ln(N), as rare as a word seen once.
std::vector<double> compute_idf_weights(const Vocabulary& vocabulary,
                                        const std::vector<std::vector<BinaryDescriptor>>& images);

}  // namespace geoflow
