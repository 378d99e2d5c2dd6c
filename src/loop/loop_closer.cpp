#include "loop/loop_closer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <mutex>

#include "common/error.h"
#include "common/stopwatch.h"
#include "loop/unified_descriptor.h"

namespace geoflow {
namespace {

const Rig& checked_rig(const std::shared_ptr<const Rig>& rig) {
  if (!rig || rig->size() == 0) throw Error("loop closer: no rig");
  return *rig;
}

BowScoring checked_scoring(const std::shared_ptr<const Vocabulary>& vocabulary) {
  if (!vocabulary || vocabulary->empty()) throw Error("loop closer: empty vocabulary");
  return vocabulary->scoring();
}

}  // namespace

LoopCloser::LoopCloser(Map* map, std::shared_ptr<const Vocabulary> vocabulary, const FeatureFrontend& frontend,
                       std::shared_ptr<const Rig> rig, const LoopCloserOptions& options)
    : map_(map),
      vocabulary_(std::move(vocabulary)),
      rig_(std::move(rig)),
      frontend_(frontend),
      options_(options),
      levels_up_(0),
      verifier_(frontend, checked_rig(rig_), options.verifier),
      database_(checked_scoring(vocabulary_), options.retrieval),
      consistency_(options.consistency_queries, options.query.connected_min_shared) {
  if (map_ == nullptr) throw Error("loop closer: null map");
  if (options_.min_keyframe_gap < 0) throw Error("loop closer: min_keyframe_gap must be >= 0");
  if (options_.max_verifications < 1) throw Error("loop closer: max_verifications must be >= 1");
  if (options_.keyframes_after_loop < 0) throw Error("loop closer: keyframes_after_loop must be >= 0");
  if (options_.global_ba_max_keyframes < 0) throw Error("loop closer: global_ba_max_keyframes must be >= 0");
  if (options_.window_keyframes_per_side < 1) throw Error("loop closer: window_keyframes_per_side must be >= 1");
  if (options_.window_max_fixed_keyframes < 0) throw Error("loop closer: window_max_fixed_keyframes must be >= 0");
  levels_up_ = direct_index_levels_up_for(*vocabulary_);
  if (options_.adapt_vocabulary && options_.adaptation.min_keyframes < 2)
    throw Error("loop closer: adaptation.min_keyframes must be >= 2");
  next_adaptation_ = options_.adaptation.min_keyframes;
}

bool LoopCloser::adapt_vocabulary_if_due(bool force) {
  if (!options_.adapt_vocabulary) return false;
  VocabularyAdaptation record;
  std::vector<std::vector<BinaryDescriptor>> images;
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    const std::vector<const KeyFrame*> keyframes = good_keyframes(*map_);
    record.keyframes = keyframes.size();
    const std::size_t last = stats_.adaptations.empty() ? 0 : stats_.adaptations.back().keyframes;
    const bool due = record.keyframes >= next_adaptation_ || (force && record.keyframes > last && record.keyframes >= 2);
    if (!due) return false;
    images = keyframe_training_images(keyframes);
  }
  record.descriptors = descriptor_count(images);
  if (record.descriptors == 0) return false;
  // The next retraining at the first doubling above this count.
  while (next_adaptation_ <= record.keyframes) next_adaptation_ *= 2;
  const Stopwatch training;
  auto adapted = std::make_shared<const Vocabulary>(train_adapted_vocabulary(images, *vocabulary_, options_.adaptation));
  record.train_ms = training.elapsed_ms();
  record.levels = adapted->levels();
  record.words = adapted->num_words();
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    const Stopwatch reindexing;
    vocabulary_ = std::move(adapted);
    levels_up_ = direct_index_levels_up_for(*vocabulary_);
    reindex_place_database(map_, *vocabulary_, levels_up_, &database_);
    // Scores of the old vocabulary are not comparable with the new one's.
    consistency_.reset();
    record.reindex_ms = reindexing.elapsed_ms();
  }
  stats_.adaptations.push_back(record);
  spdlog::info("loop: vocabulary adapted to the map's {} keyframes ({} descriptors): k {}, L {}, {} words; "
               "training {:.0f} ms, re-indexing {:.0f} ms",
               record.keyframes, record.descriptors, vocabulary_->branching(), record.levels, record.words,
               record.train_ms, record.reindex_ms);
  return true;
}

int LoopCloser::direct_index_levels_up_for(const Vocabulary& vocabulary) const {
  // The direct index sits at level 2 or deeper (ORB-SLAM: 4 levels up in its L = 6 tree).
  return std::clamp(options_.direct_index_levels_up, 0, std::max(0, vocabulary.levels() - 2));
}

LoopCloser::LoopBa LoopCloser::plan_loop_ba(KeyFrameId query, KeyFrameId candidate, bool inertial) const {
  LoopBa ba;
  ba.inertial = inertial;
  if (options_.global_ba_max_keyframes <= 0 ||
      map_->num_keyframes() <= static_cast<std::size_t>(options_.global_ba_max_keyframes)) {
    return ba;
  }
  for (KeyFrameId side : {query, candidate}) {
    for (KeyFrameId k : map_->local_keyframes(side, options_.window_keyframes_per_side)) {
      if (std::find(ba.window.begin(), ba.window.end(), k) == ba.window.end()) ba.window.push_back(k);
    }
  }
  return ba;
}

MapGlobalBaReport LoopCloser::global_ba(const LoopBa& ba, const WriteBackGuard& guard) {
  const Stopwatch solving;
  MapGlobalBaReport report =
      ba.window.empty()
          ? global_bundle_adjust_map(map_, *rig_, ba.inertial, options_.global_ba_options, guard)
          : bundle_adjust_map_window(map_, *rig_, ba.inertial, options_.global_ba_options, ba.window,
                                     options_.window_max_fixed_keyframes, guard);
  stats_.global_ba_ms.push_back(solving.elapsed_ms());
  return report;
}

MapGlobalBaReport LoopCloser::run_pending_global_ba(const WriteBackGuard& guard) {
  if (!pending_global_ba_) return MapGlobalBaReport();
  const LoopBa ba = *pending_global_ba_;
  pending_global_ba_.reset();
  const MapGlobalBaReport report = global_ba(ba, guard);
  spdlog::info("loop: global BA beside local mapping: {:.0f} ms, {} keyframes and {} points made meanwhile moved with it",
               stats_.global_ba_ms.back(), report.propagated_keyframes, report.propagated_points);
  return report;
}

void LoopCloser::switch_map(Map* map) {
  if (map == nullptr) throw Error("loop closer: null map");
  map_ = map;
  database_.clear();
  consistency_.reset();
  last_loop_keyframe_ = kNoKeyFrame;
  pending_global_ba_.reset();  // the old map's
}

LoopQueryResult LoopCloser::process_keyframe(KeyFrameId id, bool inertial, const WriteBackGuard& correction_guard) {
  LoopQueryResult result;
  result.query = id;
  const Stopwatch query;
  std::vector<PlaceCandidate> consistent;
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    KeyFrame* kf = map_->keyframe(id);
    if (kf == nullptr || kf->bad) return result;
    database_.erase_culled(*map_);
    compute_keyframe_descriptors(*vocabulary_, kf, levels_up_);
    const bool resting = last_loop_keyframe_ != kNoKeyFrame && id - last_loop_keyframe_ <= options_.keyframes_after_loop;
    if (!resting && database_.size() > 0) {
      result.queried = true;
      std::vector<PlaceCandidate> candidates = database_.detect_loop_candidates(*map_, id, options_.query);
      candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                      [&](const PlaceCandidate& c) {
                                        return id - c.keyframe < options_.min_keyframe_gap;
                                      }),
                       candidates.end());
      result.candidates = static_cast<int>(candidates.size());
      consistent = consistency_.update(*map_, candidates);
      result.consistent = static_cast<int>(consistent.size());
    }
    database_.add(*kf);
  }
  if (!result.queried) return result;
  ++stats_.queries;
  if (!consistent.empty()) ++stats_.detected;

  // Verification, best candidate first; the map is read under the lock. Without observable
  // scale the loop is a Sim(3).
  const bool sim3 = !options_.metric_scale && !inertial;
  for (const PlaceCandidate& c : consistent) {
    if (result.verified >= options_.max_verifications) break;
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    if (map_->keyframe(c.keyframe) == nullptr || map_->keyframe(c.keyframe)->bad) continue;
    result.verification = sim3 ? verifier_.verify_keyframe_sim3(*map_, id, c.keyframe)
                               : verifier_.verify_keyframe(*map_, id, c.keyframe);
    ++result.verified;
    if (result.verification.accepted) break;
  }
  result.query_ms = query.elapsed_ms();
  stats_.query_ms.push_back(result.query_ms);
  if (consistent.empty()) return result;
  if (!result.verification.accepted) {
    ++stats_.rejected;
    // Debug: a consistent area is proposed at every query until verified, mostly rejected.
    spdlog::debug("loop: keyframe {}: {} consistent candidate(s) rejected ({})", id, consistent.size(),
                 result.verification.reason);
    return result;
  }

  LoopConstraint loop;
  loop.query = id;
  loop.candidate = result.verification.candidate;
  loop.T_w_query = result.verification.T_w_b;
  loop.scale = result.verification.scale;
  loop.matches = result.verification.matches;
  LoopCorrectionOptions correction = options_.correction;
  correction.four_dof = inertial;
  correction.seven_dof = sim3;
  auto correct = [&] {
    const Stopwatch correcting;
    result.correction = correct_loop(map_, loop, correction);
    result.correction_ms = correcting.elapsed_ms();
    if (!result.correction.applied) return;
    if (options_.fuse_neighbourhoods) {
      result.fusion = fuse_loop_neighbourhoods(map_, *rig_, frontend_, id, loop.candidate, options_.fusion,
                                               result.correction.directly_corrected);
    }
    result.correction_ms = correcting.elapsed_ms();
    if (!options_.global_ba) return;
    LoopBa ba;
    {
      std::lock_guard<std::mutex> lock(map_->update_mutex());
      ba = plan_loop_ba(id, loop.candidate, inertial);
    }
    result.global_ba_window = static_cast<int>(ba.window.size());
    if (options_.defer_global_ba) {
      pending_global_ba_ = ba;
      result.global_ba_pending = true;
    } else {
      result.global_ba = global_ba(ba);
      result.global_ba_ms = stats_.global_ba_ms.back();
    }
  };
  if (correction_guard) {
    correction_guard(correct);
  } else {
    correct();
  }
  if (!result.correction.applied) {
    ++stats_.rejected;
    return result;
  }
  result.accepted = true;
  ++stats_.accepted;
  stats_.correction_ms.push_back(result.correction_ms);
  stats_.loop_queries.push_back(id);
  stats_.loop_candidates.push_back(loop.candidate);
  {
    std::lock_guard<std::mutex> lock(map_->update_mutex());
    const KeyFrame* q = map_->keyframe(id);
    const KeyFrame* c = map_->keyframe(loop.candidate);
    // The candidate is held by the correction: its pose is the one the verification used.
    stats_.closed.push_back({q != nullptr ? q->t_ns : 0, c != nullptr ? c->t_ns : 0,
                             result.verification.num_inliers, result.correction.query_correction_m,
                             c != nullptr ? c->T_w_b.inverse() * loop.T_w_query : SE3()});
  }
  last_loop_keyframe_ = id;
  consistency_.reset();
  spdlog::info(
      "loop: keyframe {} closed on keyframe {}: {} inliers, correction {:.3f} m, scale {:.3f} ({} keyframes, {} "
      "fused points, then {} fused and {} observations added over {} keyframes from {} old points), query {:.1f} ms, correction "
      "{:.1f} ms (pose graph of {} edges {:.0f} ms, {} iterations), {} {:.1f} ms",
      id, loop.candidate, result.verification.num_inliers, result.correction.query_correction_m, loop.scale,
      result.correction.keyframes, result.correction.points_fused, result.fusion.fused,
      result.fusion.observations_added, result.fusion.current_keyframes, result.fusion.old_points, result.query_ms, result.correction_ms,
      result.correction.odometry_edges + result.correction.loop_edges, 1e3 * result.correction.pose_graph.solve_time_s,
      result.correction.pose_graph.iterations,
      result.global_ba_window > 0 ? fmt::format("window BA of {} keyframes", result.global_ba_window) : std::string("global BA"),
      result.global_ba_ms);
  return result;
}

}  // namespace geoflow
