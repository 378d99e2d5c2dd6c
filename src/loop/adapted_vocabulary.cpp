#include "loop/adapted_vocabulary.h"

#include <cmath>

#include "common/error.h"
#include "features/orb/vocabulary_descriptor.h"
#include "loop/unified_descriptor.h"

namespace geoflow {

int adapted_vocabulary_levels(std::size_t descriptors, const VocabularyAdaptationOptions& o) {
  if (o.branching < 2) throw Error("vocabulary adaptation: branching must be >= 2");
  if (!(o.descriptors_per_word > 0.0)) throw Error("vocabulary adaptation: descriptors_per_word must be > 0");
  if (o.min_levels < 1 || o.max_levels < o.min_levels)
    throw Error("vocabulary adaptation: levels must satisfy 1 <= min_levels <= max_levels");
  const double words_allowed = static_cast<double>(descriptors) / o.descriptors_per_word;
  int levels = o.min_levels;
  double words = std::pow(static_cast<double>(o.branching), levels + 1);
  while (levels < o.max_levels && words <= words_allowed) {
    ++levels;
    words *= o.branching;
  }
  return levels;
}

bool is_adaptation_point(std::size_t keyframes, const VocabularyAdaptationOptions& o) {
  if (o.min_keyframes == 0 || keyframes < o.min_keyframes || keyframes % o.min_keyframes != 0) return false;
  const std::size_t ratio = keyframes / o.min_keyframes;
  return (ratio & (ratio - 1)) == 0;
}

std::vector<std::vector<BinaryDescriptor>> keyframe_training_images(const std::vector<const KeyFrame*>& keyframes) {
  std::vector<std::vector<BinaryDescriptor>> images;
  for (const KeyFrame* kf : keyframes) {
    if (kf == nullptr) continue;
    for (const KeyFrameCamera& camera : kf->cameras) {
      if (camera.features.empty() || camera.features.descriptors.empty()) continue;
      if (camera.features.kind != DescriptorKind::kBinary256) continue;
      images.push_back(binary_descriptors_from_mat(camera.features.descriptors));
    }
  }
  return images;
}

std::size_t descriptor_count(const std::vector<std::vector<BinaryDescriptor>>& images) {
  std::size_t descriptors = 0;
  for (const auto& image : images) descriptors += image.size();
  return descriptors;
}

std::vector<const KeyFrame*> good_keyframes(const Map& map) {
  std::vector<const KeyFrame*> out;
  for (KeyFrameId id : map.keyframe_ids()) {
    const KeyFrame* kf = map.keyframe(id);
    if (kf != nullptr && !kf->bad) out.push_back(kf);
  }
  return out;
}

Vocabulary train_adapted_vocabulary(const std::vector<std::vector<BinaryDescriptor>>& images,
                                    const Vocabulary& reference, const VocabularyAdaptationOptions& o) {
  const std::size_t descriptors = descriptor_count(images);
  if (descriptors == 0) throw Error("vocabulary adaptation: the keyframes have no descriptors");
  VocabularyTrainingOptions t;
  t.branching = o.branching;
  t.levels = adapted_vocabulary_levels(descriptors, o);
  t.weighting = reference.empty() ? BowWeighting::kTfIdf : reference.weighting();
  t.scoring = reference.empty() ? BowScoring::kL1 : reference.scoring();
  t.max_iterations = o.max_iterations;
  t.seed = o.seed;
  t.threads = o.threads;
  return train_vocabulary(images, t).vocabulary;
}

std::size_t reindex_place_database(Map* map, const Vocabulary& vocabulary, int levels_up, PlaceDatabase* database) {
  if (map == nullptr || database == nullptr) throw Error("vocabulary adaptation: null map or database");
  std::vector<KeyFrameId> held;
  for (KeyFrameId id : map->keyframe_ids()) {
    if (database->contains(id)) held.push_back(id);
  }
  database->clear();
  for (KeyFrameId id : map->keyframe_ids()) compute_keyframe_descriptors(vocabulary, map->keyframe(id), levels_up);
  for (KeyFrameId id : held) database->add(*map->keyframe(id));
  return database->size();
}

Vocabulary reweighted_vocabulary(const Vocabulary& base, const std::vector<std::vector<BinaryDescriptor>>& images) {
  Vocabulary out = base;
  out.set_word_weights(compute_idf_weights(base, images));
  return out;
}

}  // namespace geoflow
