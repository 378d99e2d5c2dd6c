#include "loop/place_database.h"

#include <algorithm>
#include <cstdlib>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

bool better(const PlaceCandidate& a, const PlaceCandidate& b) {
  if (a.score != b.score) return a.score > b.score;
  return a.keyframe < b.keyframe;
}

}  // namespace

const char* place_retrieval_name(PlaceRetrieval mode) {
  switch (mode) {
    case PlaceRetrieval::kUnified:
      return "unified";
    case PlaceRetrieval::kReferenceCamera:
      return "reference-camera";
  }
  return "unknown";
}

PlaceDatabase::PlaceDatabase(BowScoring scoring, PlaceRetrieval mode)
    : scoring_(scoring), mode_(mode), bow_(scoring) {}

const GlobalDescriptor& PlaceDatabase::descriptor_of(const KeyFrame& keyframe) const {
  if (mode_ == PlaceRetrieval::kUnified) return keyframe.unified_descriptor;
  static const GlobalDescriptor kEmpty;  // immutable: a keyframe without cameras has no vector
  if (keyframe.cameras.empty()) return kEmpty;
  return keyframe.cameras[0].features.global;
}

GlobalDescriptor PlaceDatabase::query_descriptor(const std::vector<FeatureSet>& cameras,
                                                 const GlobalDescriptor& unified) const {
  if (mode_ == PlaceRetrieval::kUnified) return unified;
  GlobalDescriptor out;
  if (!cameras.empty()) {
    out.bow = cameras[0].global.bow;
    out.dense = cameras[0].global.dense;
  }
  return out;
}

void PlaceDatabase::add(const KeyFrame& keyframe) {
  const GlobalDescriptor& d = descriptor_of(keyframe);
  if (d.is_sparse() && d.is_dense()) {
    throw Error("place database: keyframe " + std::to_string(keyframe.id) +
                " has both a sparse and a dense vector");
  }
  const int form = d.empty() ? 0 : (d.is_sparse() ? 1 : 2);
  if (form != 0 && form_ != 0 && form != form_) {
    throw Error("place database: keyframe " + std::to_string(keyframe.id) + " has a " +
                (form == 1 ? "sparse" : "dense") + " vector, the database holds " +
                (form_ == 1 ? "sparse" : "dense") + " ones");
  }
  if (form == 2 && form_ == 2 && d.dense.size() != dense_length_) {
    throw Error("place database: keyframe " + std::to_string(keyframe.id) + " has a dense vector of length " +
                std::to_string(d.dense.size()) + ", the database " + std::to_string(dense_length_));
  }
  erase(keyframe.id);
  if (form == 0) return;
  form_ = form;
  Entry entry;
  if (form == 1) {
    entry.bow_id = bow_.add(d.bow);
    bow_owner_[entry.bow_id] = keyframe.id;
  } else {
    dense_length_ = d.dense.size();
    entry.dense = d.dense;
  }
  entries_[keyframe.id] = std::move(entry);
}

void PlaceDatabase::erase(KeyFrameId id) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  if (form_ == 1) {
    bow_.erase(it->second.bow_id);
    bow_owner_.erase(it->second.bow_id);
  }
  entries_.erase(it);
}

std::size_t PlaceDatabase::erase_culled(const Map& map) {
  std::vector<KeyFrameId> gone;
  for (const auto& [id, entry] : entries_) {
    const KeyFrame* kf = map.keyframe(id);
    if (kf == nullptr || kf->bad) gone.push_back(id);
  }
  for (KeyFrameId id : gone) erase(id);
  return gone.size();
}

void PlaceDatabase::clear() {
  bow_.clear();
  entries_.clear();
  bow_owner_.clear();
  form_ = 0;
  dense_length_ = 0;
}

double PlaceDatabase::similarity(const GlobalDescriptor& q, KeyFrameId id) const {
  auto it = entries_.find(id);
  if (it == entries_.end()) return 0.0;
  if (form_ == 1) return q.is_sparse() ? bow_score(scoring_, q.bow, bow_.entry(it->second.bow_id)) : 0.0;
  if (!q.is_dense() || q.dense.size() != it->second.dense.size()) return 0.0;
  return static_cast<double>(q.dense.dot(it->second.dense));
}

std::vector<PlaceCandidate> PlaceDatabase::rank(const GlobalDescriptor& q) const {
  std::vector<PlaceCandidate> out;
  if (entries_.empty() || q.empty()) return out;
  if (form_ == 1) {
    if (!q.is_sparse()) return out;
    for (const BowDatabase::Result& r : bow_.query(q.bow, bow_.size())) {
      PlaceCandidate c;
      c.keyframe = bow_owner_.at(r.id);
      c.score = r.score;
      c.shared_words = r.shared_words;
      out.push_back(c);
    }
  } else {
    if (!q.is_dense()) return out;
    for (const auto& [id, entry] : entries_) {
      if (entry.dense.size() != q.dense.size()) continue;
      PlaceCandidate c;
      c.keyframe = id;
      c.score = static_cast<double>(q.dense.dot(entry.dense));
      out.push_back(c);
    }
  }
  std::sort(out.begin(), out.end(), better);
  return out;
}

std::vector<PlaceCandidate> PlaceDatabase::grouped_candidates(
    const Map& map, const GlobalDescriptor& q, const std::function<bool(const KeyFrame&)>& excluded,
    double bar, const PlaceQueryOptions& o) const {
  // Keyframes worth scoring: known and good in the map, not excluded, and (sparse) sharing
  // enough words with the query.
  std::vector<PlaceCandidate> ranked;
  int max_shared = 0;
  for (const PlaceCandidate& c : rank(q)) {
    const KeyFrame* kf = map.keyframe(c.keyframe);
    if (kf == nullptr || kf->bad || excluded(*kf)) continue;
    ranked.push_back(c);
    max_shared = std::max(max_shared, c.shared_words);
  }
  const bool sparse = form_ == 1;
  const double min_shared = o.min_common_words_ratio * max_shared;
  std::map<KeyFrameId, PlaceCandidate> scored;
  for (const PlaceCandidate& c : ranked) {
    if (sparse && !(c.shared_words > min_shared) && c.shared_words != max_shared) continue;
    scored[c.keyframe] = c;
  }

  // Cumulative covisibility scoring: each candidate above the bar sums the scores of the
  // scored keyframes among its best connected ones; the group is represented by its best.
  std::vector<PlaceCandidate> groups;
  double best_group = 0.0;
  for (const auto& [id, c] : scored) {
    if (c.score < bar) continue;
    PlaceCandidate group = c;
    group.group_score = c.score;
    const auto connected = map.covisible_keyframes(id, o.connected_min_shared);
    const std::size_t n =
        std::min<std::size_t>(connected.size(), static_cast<std::size_t>(std::max(0, o.group_size)));
    for (std::size_t i = 0; i < n; ++i) {
      auto it = scored.find(connected[i].first);
      if (it == scored.end()) continue;
      group.group_score += it->second.score;
      if (it->second.score > group.score) {
        group.keyframe = it->first;
        group.score = it->second.score;
        group.shared_words = it->second.shared_words;
      }
    }
    best_group = std::max(best_group, group.group_score);
    groups.push_back(group);
  }
  std::sort(groups.begin(), groups.end(), [](const PlaceCandidate& a, const PlaceCandidate& b) {
    if (a.group_score != b.group_score) return a.group_score > b.group_score;
    return a.keyframe < b.keyframe;
  });
  std::vector<PlaceCandidate> out;
  const double retain = o.group_score_ratio * best_group;
  for (const PlaceCandidate& g : groups) {
    if (!(g.group_score > retain) && g.group_score != best_group) continue;
    const bool seen = std::any_of(out.begin(), out.end(),
                                  [&](const PlaceCandidate& c) { return c.keyframe == g.keyframe; });
    if (seen) continue;
    out.push_back(g);
    if (o.max_candidates > 0 && out.size() >= o.max_candidates) break;
  }
  return out;
}

std::vector<PlaceCandidate> PlaceDatabase::detect_loop_candidates(const Map& map, KeyFrameId query,
                                                                  const PlaceQueryOptions& o) const {
  const KeyFrame* qkf = map.keyframe(query);
  if (qkf == nullptr) throw Error("place database: unknown query keyframe " + std::to_string(query));
  const GlobalDescriptor& q = descriptor_of(*qkf);
  if (q.empty()) return {};
  std::vector<KeyFrameId> connected;
  for (const auto& [id, shared] : map.covisible_keyframes(query, o.connected_min_shared)) {
    (void)shared;
    connected.push_back(id);
  }
  std::sort(connected.begin(), connected.end());
  double bar = 0.0;
  if (o.use_neighbour_score_bar) {
    bool any = false;
    double lowest = 0.0;
    for (KeyFrameId id : connected) {
      if (!contains(id)) continue;
      const double s = similarity(q, id);
      lowest = any ? std::min(lowest, s) : s;
      any = true;
    }
    bar = lowest;
  }
  const int64_t t_query = qkf->t_ns;
  auto excluded = [&](const KeyFrame& kf) {
    if (kf.id == query) return true;
    if (std::binary_search(connected.begin(), connected.end(), kf.id)) return true;
    return o.exclude_recent_ns > 0 && std::llabs(kf.t_ns - t_query) < o.exclude_recent_ns;
  };
  return grouped_candidates(map, q, excluded, bar, o);
}

std::vector<PlaceCandidate> PlaceDatabase::relocalization_candidates(const Map& map,
                                                                     const GlobalDescriptor& query,
                                                                     const PlaceQueryOptions& o) const {
  return grouped_candidates(
      map, query, [](const KeyFrame&) { return false; }, 0.0, o);
}

}  // namespace geoflow
