// The unified cross-view place descriptor A({v_k}) of a multi-camera keyframe or frame: sparse
// BoW vectors summed word by word and renormalised, or dense vectors summed and L2-normalised.
#pragma once

#include <vector>

#include "features/feature_types.h"
#include "features/orb/bow_vector.h"
#include "features/orb/vocabulary.h"
#include "map/keyframe.h"

namespace geoflow {

// A({v_k}): empty descriptors (a black or featureless camera) contribute nothing. Sparse: the
// BoW vectors are added word by word (each v_k as its producer normalised it, so every camera
// weighs the same) and the sum is normalised with bow_scoring_norm(scoring). Dense: the vectors
// are added and the sum L2-normalised. The result has no direct index (bow_features is per
// camera). All empty -> an empty descriptor. Throws Error when sparse and dense descriptors are
// mixed or dense ones differ in length.
GlobalDescriptor unify_global_descriptors(const std::vector<const GlobalDescriptor*>& per_camera,
                                          BowScoring scoring);
GlobalDescriptor unify_global_descriptors(const std::vector<GlobalDescriptor>& per_camera,
                                          BowScoring scoring);

// Transforms every camera's binary descriptors with the vocabulary (fills each FeatureSet's
// global.bow and global.bow_features; a camera without features gets an empty global
// descriptor) and returns their unified descriptor. For a frame to relocalise.
GlobalDescriptor transform_and_unify(const Vocabulary& vocabulary, std::vector<FeatureSet>* cameras,
                                     int levels_up = kDefaultDirectIndexLevelsUp);

// The same for a keyframe: every camera's features.global, then keyframe->unified_descriptor.
void compute_keyframe_descriptors(const Vocabulary& vocabulary, KeyFrame* keyframe,
                                  int levels_up = kDefaultDirectIndexLevelsUp);

}  // namespace geoflow
