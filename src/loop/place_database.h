// The place-recognition database of keyframes (id -> global vector, inverted index over BoW
// words) and ORB-SLAM's candidate queries with cumulative covisibility scoring.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "features/feature_types.h"
#include "features/orb/bow_database.h"
#include "map/map.h"

namespace geoflow {

// Which vector of a keyframe is stored and queried.
enum class PlaceRetrieval {
  kUnified,          // A({v_k}) of all cameras (the paper): keyframe.unified_descriptor
  kReferenceCamera,  // camera 0's v_0 alone (ORB-SLAM3 on a rig): the per-camera baseline
};

const char* place_retrieval_name(PlaceRetrieval mode);

struct PlaceQueryOptions {
  // Keyframes sharing at least this many map points are "connected" (ORB-SLAM's covisibility
  // graph edges): the query's connected keyframes are excluded from loop candidates and set the
  // score bar; a candidate's connected keyframes form its group.
  int connected_min_shared = 15;
  // A candidate's group: it and its best `group_size` connected keyframes.
  int group_size = 10;
  // Only keyframes sharing more than this fraction of the best candidate's shared words are
  // scored (sparse vectors only).
  double min_common_words_ratio = 0.8;
  // Groups whose accumulated score exceeds this fraction of the best group's are kept.
  double group_score_ratio = 0.75;
  // Loop detection: keyframes closer in time than this to the query are excluded too.
  int64_t exclude_recent_ns = 0;
  // Loop detection: candidates must score at least the lowest score of the query against its
  // connected keyframes (ORB-SLAM's bar).
  bool use_neighbour_score_bar = true;
  // At most this many candidates (0 = all kept groups).
  std::size_t max_candidates = 0;
};

struct PlaceCandidate {
  KeyFrameId keyframe = kNoKeyFrame;  // the best-scoring keyframe of its group
  double score = 0.0;                 // its own similarity to the query
  double group_score = 0.0;           // accumulated over its group
  int shared_words = 0;               // sparse only
};

class PlaceDatabase {
 public:
  // scoring: the vocabulary's (sparse vectors); dense vectors are compared by dot product.
  // Throws Error for KL scoring.
  explicit PlaceDatabase(BowScoring scoring = BowScoring::kL1,
                         PlaceRetrieval mode = PlaceRetrieval::kUnified);

  PlaceRetrieval mode() const { return mode_; }
  BowScoring scoring() const { return scoring_; }

  // The vector this database stores for a keyframe under its mode (may be empty).
  const GlobalDescriptor& descriptor_of(const KeyFrame& keyframe) const;
  // The query vector of a frame's cameras under the mode: `unified` for kUnified, camera 0's
  // global descriptor for kReferenceCamera (empty without cameras).
  GlobalDescriptor query_descriptor(const std::vector<FeatureSet>& cameras,
                                    const GlobalDescriptor& unified) const;

  // Adds (or replaces) a keyframe's vector. A keyframe whose vector is empty (e.g. camera 0
  // black under kReferenceCamera) is stored as absent and never retrieved. Throws Error when
  // the vector's form (sparse / dense) or dense length differs from earlier entries.
  void add(const KeyFrame& keyframe);
  void erase(KeyFrameId id);  // no-op for unknown ids
  // Erases the entries of keyframes that `map` has culled or no longer holds (their vectors
  // are gone, and their postings slowed every query); returns how many.
  std::size_t erase_culled(const Map& map);
  bool contains(KeyFrameId id) const { return entries_.count(id) > 0; }
  std::size_t size() const { return entries_.size(); }
  void clear();

  // Raw similarity ranking of every stored keyframe sharing anything with q, best first (ties
  // by id); shared_words filled for sparse vectors.
  std::vector<PlaceCandidate> rank(const GlobalDescriptor& q) const;

  // Loop candidates for keyframe `query` of `map` (ORB-SLAM's DetectLoopCandidates): its
  // connected keyframes and those within exclude_recent_ns are excluded, the lowest score
  // against its connected keyframes is the bar, keyframes with enough shared words are
  // scored, each scored keyframe's group accumulates the scores of its connected keyframes
  // that were scored too, and the best keyframe of every group above group_score_ratio of the
  // best group is returned, best group first. Keyframes unknown to or bad in the map are
  // ignored. Throws Error for an unknown query keyframe.
  std::vector<PlaceCandidate> detect_loop_candidates(
      const Map& map, KeyFrameId query, const PlaceQueryOptions& options = PlaceQueryOptions()) const;

  // Relocalization candidates for a frame's query vector (see query_descriptor): the same
  // scoring without exclusions or bar.
  std::vector<PlaceCandidate> relocalization_candidates(
      const Map& map, const GlobalDescriptor& query,
      const PlaceQueryOptions& options = PlaceQueryOptions()) const;

 private:
  struct Entry {
    uint32_t bow_id = 0;  // in bow_ (sparse)
    Eigen::VectorXf dense;
  };
  double similarity(const GlobalDescriptor& q, KeyFrameId id) const;
  std::vector<PlaceCandidate> grouped_candidates(const Map& map, const GlobalDescriptor& q,
                                                 const std::function<bool(const KeyFrame&)>& excluded,
                                                 double bar, const PlaceQueryOptions& options) const;

  BowScoring scoring_;
  PlaceRetrieval mode_;
  BowDatabase bow_;
  std::map<KeyFrameId, Entry> entries_;
  std::map<uint32_t, KeyFrameId> bow_owner_;  // bow_ id -> keyframe
  int form_ = 0;                              // 0 none yet, 1 sparse, 2 dense
  Eigen::Index dense_length_ = 0;
};

}  // namespace geoflow
