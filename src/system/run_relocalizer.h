// Relocalization inside a SLAM run: the tracked frame's own keypoints, described, queried
// against a map of the run (place database over its keyframes, multi-camera PnP verification).
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "camera/rig.h"
#include "features/frontend.h"
#include "features/orb/vocabulary.h"
#include "io/config.h"
#include "map/frame.h"
#include "map/map.h"
#include "system/relocalizer.h"

namespace geoflow {

// The relocalizer options the configuration means (loop.retrieval, candidates, min_inliers,
// RANSAC); no wall-clock caps when deterministic. With loop closure running, the direct index
// sits at the loop closer's level, since both write the keyframes' direct indices (a query and
// a candidate indexed at different levels share no nodes); otherwise at the Relocalizer's
// default level 1, whose recall is better (docs/multi_session.md).
RelocalizerOptions run_relocalizer_options(const SystemConfig& config, const Vocabulary& vocabulary,
                                           bool deterministic, bool loop_closing);

// Map links for a tracked frame from relocalization matches on features extracted from its
// images: each match goes to the frame's keypoint of the same camera nearest to the matched
// keypoint, within max_px (one match per keypoint). Returns the links made.
int transfer_matches(const std::vector<PointMatch>& matches, const std::vector<FeatureSet>& extracted,
                     double max_px, Frame* frame);

class RunRelocalizer {
 public:
  // vocabulary, frontend and rig must outlive the relocalizer.
  RunRelocalizer(std::shared_ptr<const Vocabulary> vocabulary, const FeatureFrontend& frontend,
                 std::shared_ptr<const Rig> rig, const RelocalizerOptions& options, int border_px);

  // Features of a frame's images for a query (frontend extraction inside the valid masks; a
  // camera without an image has none).
  std::vector<FeatureSet> extract(const Frame& frame) const;

  // One attempt of `cameras` against `map` under its update mutex: keyframes without place
  // descriptors get them, the place database is rebuilt when the map's keyframes changed.
  // A map without keyframes fails ("the map has no keyframes").
  RelocalizationAttempt relocalize(Map* map, std::vector<FeatureSet>* cameras);

  // Drops the database (call when a map it was built for is destroyed or merged).
  void forget();
  // Swaps in another vocabulary (loop.adapt_vocabulary) and the direct-index level that goes
  // with it; the database is rebuilt, and every keyframe of a map it queries next has its
  // place descriptors recomputed once with the new vocabulary.
  void set_vocabulary(std::shared_ptr<const Vocabulary> vocabulary, int direct_index_levels_up);

  const Vocabulary& vocabulary() const { return *vocabulary_; }
  const RelocalizerOptions& options() const { return options_; }

 private:
  std::shared_ptr<const Vocabulary> vocabulary_;
  const FeatureFrontend& frontend_;
  std::shared_ptr<const Rig> rig_;
  RelocalizerOptions options_;
  std::vector<cv::Mat> masks_;
  // The database of the map it was built for, and that map's keyframes at the time.
  const Map* built_for_ = nullptr;
  std::vector<KeyFrameId> built_keyframes_;
  std::unique_ptr<Relocalizer> relocalizer_;
  // After set_vocabulary: the maps whose keyframes were re-described with it since.
  bool swapped_ = false;
  std::vector<const Map*> redescribed_;
};

}  // namespace geoflow
