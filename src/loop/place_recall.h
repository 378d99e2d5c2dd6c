// Place-recognition recall of a vocabulary on a saved map: every keyframe queries the database
// of the earlier ones, and its top answers are scored against ground-truth poses.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "features/orb/vocabulary.h"
#include "geometry/se3.h"
#include "loop/adapted_vocabulary.h"
#include "loop/place_database.h"
#include "map/keyframe.h"

namespace geoflow {

// Which vocabulary answers each query.
enum class RecallVocabulary {
  kFixed,       // the given vocabulary throughout
  kAdapted,     // retrained on the keyframes before the query at doubling counts (the last one's)
  kReweighted,  // the given tree, IDF weights re-estimated at the same points on the same keyframes
};
const char* recall_vocabulary_name(RecallVocabulary variant);

struct PlaceRecallOptions {
  // A database keyframe is a true match of the query when its ground-truth position is within
  // max_distance_m and its body orientation within max_angle_deg (relative rotation angle).
  double max_distance_m = 1.0;
  double max_angle_deg = 30.0;
  // Keyframes less than this much older than the query are not in its database (as loop
  // detection's exclude_recent_ns keeps the query's own recent past out).
  int64_t exclude_recent_ns = 3'000'000'000;
  PlaceRetrieval retrieval = PlaceRetrieval::kUnified;
  std::size_t top_n = 5;  // recall@top_n besides recall@1
  VocabularyAdaptationOptions adaptation;  // kAdapted / kReweighted schedule and training
};

struct PlaceRecallResult {
  std::size_t keyframes = 0;
  std::size_t queries = 0;           // keyframes with a non-empty database
  std::size_t with_true_match = 0;   // ... of which have a true match in their database
  std::size_t top1_true = 0;         // top-1 answer is a true match
  std::size_t topn_true = 0;         // a true match among the top_n answers
  std::size_t answered = 0;          // queries with any answer
  std::vector<VocabularyAdaptation> retrainings;  // kAdapted / kReweighted: one per retraining
  double recall_at_1() const { return with_true_match ? double(top1_true) / with_true_match : 0.0; }
  double recall_at_n() const { return with_true_match ? double(topn_true) / with_true_match : 0.0; }
  // Over every answered query (those without a true match in the database count as false).
  double precision_at_1() const { return answered ? double(top1_true) / answered : 0.0; }
};

// keyframes: in time order, with their ORB descriptors (their global descriptors are
// overwritten); truth: one ground-truth body pose per keyframe. Throws Error for mismatched
// sizes, keyframes out of time order or an empty vocabulary.
PlaceRecallResult measure_place_recall(std::vector<KeyFrame> keyframes, const std::vector<SE3>& truth,
                                       const Vocabulary& vocabulary, RecallVocabulary variant,
                                       const PlaceRecallOptions& options = PlaceRecallOptions());

}  // namespace geoflow
