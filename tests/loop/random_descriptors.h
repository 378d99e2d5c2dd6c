// Random 256-bit ORB-like descriptors for the place-recognition tests (explicit generator, so
// every test draws reproducibly).
#pragma once

#include <cstdint>
#include <random>

#include <vector>

#include <opencv2/core.hpp>

#include "features/orb/vocabulary_training.h"

namespace geoflow::test {

// `rows` descriptors of 32 uniformly random bytes each (CV_8U, rows x 32).
inline cv::Mat random_descriptors(int rows, std::mt19937_64* rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat d(rows, 32, CV_8U);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(*rng));
  return d;
}

// A k 10 vocabulary of `levels` trained on `images` images of `rows` random descriptors drawn
// with `seed`: one that has never seen a test's own descriptors (as the default has not).
inline Vocabulary random_vocabulary(int images, int rows, int levels, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<cv::Mat> training;
  for (int i = 0; i < images; ++i) training.push_back(random_descriptors(rows, &rng));
  VocabularyTrainingOptions t;
  t.branching = 10;
  t.levels = levels;
  return train_vocabulary(training, t).vocabulary;
}

}  // namespace geoflow::test
