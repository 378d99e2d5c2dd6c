#include "loop/unified_descriptor.h"

#include <string>

#include "common/error.h"

namespace geoflow {

GlobalDescriptor unify_global_descriptors(const std::vector<const GlobalDescriptor*>& per_camera,
                                          BowScoring scoring) {
  GlobalDescriptor out;
  bool any_sparse = false, any_dense = false;
  for (std::size_t k = 0; k < per_camera.size(); ++k) {
    const GlobalDescriptor* d = per_camera[k];
    if (d == nullptr || d->empty()) continue;
    if (d->is_sparse() && d->is_dense()) {
      throw Error("unified descriptor: camera " + std::to_string(k) +
                  " holds both a sparse and a dense global descriptor");
    }
    if (d->is_sparse()) {
      any_sparse = true;
      for (const auto& [word, weight] : d->bow) out.bow[word] += weight;
    } else {
      any_dense = true;
      if (out.dense.size() == 0) {
        out.dense = d->dense;
      } else if (out.dense.size() != d->dense.size()) {
        throw Error("unified descriptor: camera " + std::to_string(k) + " has a dense descriptor of length " +
                    std::to_string(d->dense.size()) + ", others " + std::to_string(out.dense.size()));
      } else {
        out.dense += d->dense;
      }
    }
    if (any_sparse && any_dense) {
      throw Error("unified descriptor: sparse (BoW) and dense descriptors cannot be aggregated together");
    }
  }
  if (any_sparse) normalize_bow(&out.bow, bow_scoring_norm(scoring));
  if (any_dense) {
    const float n = out.dense.norm();
    // Opposite dense vectors can cancel; a zero sum carries no appearance evidence.
    if (n > 0.0f)
      out.dense /= n;
    else
      out.dense.resize(0);
  }
  return out;
}

GlobalDescriptor unify_global_descriptors(const std::vector<GlobalDescriptor>& per_camera,
                                          BowScoring scoring) {
  std::vector<const GlobalDescriptor*> pointers;
  pointers.reserve(per_camera.size());
  for (const GlobalDescriptor& d : per_camera) pointers.push_back(&d);
  return unify_global_descriptors(pointers, scoring);
}

GlobalDescriptor transform_and_unify(const Vocabulary& vocabulary, std::vector<FeatureSet>* cameras,
                                     int levels_up) {
  if (cameras == nullptr) throw Error("unified descriptor: null camera list");
  std::vector<const GlobalDescriptor*> pointers;
  for (FeatureSet& features : *cameras) {
    if (features.empty()) {
      features.global.clear();
    } else {
      vocabulary.transform(&features, levels_up);
    }
    pointers.push_back(&features.global);
  }
  return unify_global_descriptors(pointers, vocabulary.scoring());
}

void compute_keyframe_descriptors(const Vocabulary& vocabulary, KeyFrame* keyframe, int levels_up) {
  if (keyframe == nullptr) throw Error("unified descriptor: null keyframe");
  std::vector<const GlobalDescriptor*> pointers;
  for (KeyFrameCamera& camera : keyframe->cameras) {
    if (camera.features.empty()) {
      camera.features.global.clear();
    } else {
      vocabulary.transform(&camera.features, levels_up);
    }
    pointers.push_back(&camera.features.global);
  }
  keyframe->unified_descriptor = unify_global_descriptors(pointers, vocabulary.scoring());
}

}  // namespace geoflow
