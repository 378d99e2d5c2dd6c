#include "loop/place_recall.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/stopwatch.h"
#include "loop/unified_descriptor.h"

namespace geoflow {
namespace {

bool same_place(const SE3& a, const SE3& b, const PlaceRecallOptions& o) {
  if ((a.translation() - b.translation()).norm() > o.max_distance_m) return false;
  const double angle = Eigen::AngleAxisd(a.quaternion().conjugate() * b.quaternion()).angle();
  return angle * 180.0 / M_PI <= o.max_angle_deg;
}

}  // namespace

const char* recall_vocabulary_name(RecallVocabulary variant) {
  switch (variant) {
    case RecallVocabulary::kFixed:
      return "fixed";
    case RecallVocabulary::kAdapted:
      return "adapted";
    case RecallVocabulary::kReweighted:
      return "reweighted";
  }
  return "unknown";
}

PlaceRecallResult measure_place_recall(std::vector<KeyFrame> keyframes, const std::vector<SE3>& truth,
                                       const Vocabulary& vocabulary, RecallVocabulary variant,
                                       const PlaceRecallOptions& o) {
  if (vocabulary.empty()) throw Error("place recall: empty vocabulary");
  if (truth.size() != keyframes.size()) throw Error("place recall: one ground-truth pose per keyframe is needed");
  for (std::size_t i = 1; i < keyframes.size(); ++i) {
    if (keyframes[i].t_ns < keyframes[i - 1].t_ns) throw Error("place recall: keyframes out of time order");
  }
  PlaceRecallResult result;
  result.keyframes = keyframes.size();
  auto current = std::make_shared<Vocabulary>(vocabulary);
  PlaceDatabase database(vocabulary.scoring(), o.retrieval);
  // The database holds keyframes [0, added); the direct index is not used by the ranking.
  std::size_t added = 0;
  for (std::size_t q = 0; q < keyframes.size(); ++q) {
    if (variant != RecallVocabulary::kFixed && is_adaptation_point(q, o.adaptation)) {
      std::vector<const KeyFrame*> before;
      for (std::size_t i = 0; i < q; ++i) before.push_back(&keyframes[i]);
      const auto images = keyframe_training_images(before);
      VocabularyAdaptation r;
      r.keyframes = q;
      r.descriptors = descriptor_count(images);
      const Stopwatch training;
      current = std::make_shared<Vocabulary>(variant == RecallVocabulary::kAdapted
                                                 ? train_adapted_vocabulary(images, vocabulary, o.adaptation)
                                                 : reweighted_vocabulary(vocabulary, images));
      r.train_ms = training.elapsed_ms();
      r.levels = current->levels();
      r.words = current->num_words();
      const Stopwatch reindexing;
      database.clear();
      for (std::size_t i = 0; i < added; ++i) {
        compute_keyframe_descriptors(*current, &keyframes[i], 0);
        database.add(keyframes[i]);
      }
      r.reindex_ms = reindexing.elapsed_ms();
      result.retrainings.push_back(r);
    }
    const int64_t t_query = keyframes[q].t_ns;
    while (added < q && t_query - keyframes[added].t_ns >= o.exclude_recent_ns) {
      compute_keyframe_descriptors(*current, &keyframes[added], 0);
      database.add(keyframes[added]);
      ++added;
    }
    if (added == 0) continue;
    ++result.queries;
    bool has_true = false;
    for (std::size_t i = 0; i < added && !has_true; ++i) has_true = same_place(truth[q], truth[i], o);
    if (has_true) ++result.with_true_match;
    compute_keyframe_descriptors(*current, &keyframes[q], 0);
    const auto ranked = database.rank(database.descriptor_of(keyframes[q]));
    if (ranked.empty()) continue;
    ++result.answered;
    // Database keyframe ids -> their index (ids grow with time, the vector is in time order).
    auto index_of = [&](KeyFrameId id) {
      for (std::size_t i = 0; i < added; ++i)
        if (keyframes[i].id == id) return i;
      throw Error("place recall: database answered an unknown keyframe");
    };
    const std::size_t n = std::min(o.top_n, ranked.size());
    for (std::size_t r = 0; r < n; ++r) {
      if (!same_place(truth[q], truth[index_of(ranked[r].keyframe)], o)) continue;
      if (r == 0) ++result.top1_true;
      ++result.topn_true;
      break;
    }
  }
  return result;
}

}  // namespace geoflow
