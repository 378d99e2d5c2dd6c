// Relocalization of a multi-camera frame against a loaded map: unified (or camera-0) place
// query over the map's keyframes, then geometric verification of the best candidates (gPnP + BA).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "features/frontend.h"
#include "features/orb/vocabulary.h"
#include "geometry/se3.h"
#include "io/config.h"
#include "loop/loop_verifier.h"
#include "loop/place_database.h"
#include "map/map.h"

namespace geoflow {

struct RelocalizerOptions {
  PlaceRetrieval retrieval = PlaceRetrieval::kUnified;
  // The best place candidates verified per attempt (config loop.candidates).
  int candidates = 3;
  // Direct-index level for BoW-guided matching: this many levels above the vocabulary's words;
  // <= 0 picks level 1 (the root's children), whatever the tree's depth. Coarser than ORB-SLAM's
  // level 2 (4 above the words of a 6-level tree): relocalization is not time-critical and the
  // recall matters. Measured on session 2 of room-rig3-fisheye with camera 0 black (k = 10,
  // L = 5): level 2 left 7-13 BoW matches (< 15) and relocalized at frame 12; level 1 at frame 0.
  int direct_index_levels_up = 0;
  PlaceQueryOptions query;
  LoopVerifierOptions verifier;  // verifier.min_inliers is gamma (config loop.min_inliers)
};

// The options the configuration means (loop.retrieval, candidates, min_inliers, RANSAC
// iterations, run.seed); no wall-clock cap on the verifier's BA when deterministic.
RelocalizerOptions relocalizer_options_from_config(const SystemConfig& config, bool deterministic);

// The direct-index levels_up that `options` means for `vocabulary`.
int relocalizer_levels_up(const RelocalizerOptions& options, const Vocabulary& vocabulary);

// Recomputes every good keyframe's per-camera BoW vectors, direct indices and unified
// descriptor with `vocabulary`. Always recomputed, also when the saved keyframes carry
// descriptors: the map file does not say which vocabulary made them, and query and database
// vectors from different vocabularies would compare as noise. Returns the keyframes computed.
std::size_t compute_place_descriptors(Map* map, const Vocabulary& vocabulary, int levels_up);

struct RelocalizationAttempt {
  bool success = false;
  SE3 T_w_b;                            // the frame's body pose in the map (when success)
  KeyFrameId keyframe = kNoKeyFrame;    // the verified candidate
  int num_inliers = 0;                  // of the accepted (or best rejected) verification
  std::vector<int> inliers_per_camera;
  std::vector<PointMatch> matches;       // the accepted verification's inliers
  std::size_t num_candidates = 0;       // place candidates the query returned
  std::size_t num_verified = 0;         // of those, verified
  double ms = 0.0;                      // wall time of the attempt (query + verifications)
  std::string reason;                   // why it failed (empty on success)
};

class Relocalizer {
 public:
  // Builds the place database over the map's good keyframes, whose descriptors must come from
  // `vocabulary` (compute_place_descriptors). map, rig, frontend and vocabulary must outlive
  // the relocalizer. Throws Error for a map without keyframes, a rig unlike the map's camera
  // count, or options out of range.
  Relocalizer(const Map& map, const Rig& rig, const FeatureFrontend& frontend, const Vocabulary& vocabulary,
              const RelocalizerOptions& options = RelocalizerOptions());

  // One attempt for a frame's per-camera features (one FeatureSet per rig camera; a black
  // camera has none). Fills each camera's global descriptor and direct index. The first of
  // the `candidates` best place candidates that verification accepts wins.
  RelocalizationAttempt relocalize(std::vector<FeatureSet>* cameras) const;

  const PlaceDatabase& database() const { return database_; }
  const RelocalizerOptions& options() const { return options_; }
  int levels_up() const { return levels_up_; }

 private:
  const Map& map_;
  const Vocabulary& vocabulary_;
  RelocalizerOptions options_;
  int levels_up_ = 0;
  PlaceDatabase database_;
  LoopVerifier verifier_;
};

}  // namespace geoflow
