#include "system/relocalizer.h"

#include <limits>

#include <algorithm>
#include <chrono>

#include "common/error.h"
#include "loop/unified_descriptor.h"

namespace geoflow {

RelocalizerOptions relocalizer_options_from_config(const SystemConfig& config, bool deterministic) {
  RelocalizerOptions o;
  o.retrieval = config.loop.retrieval == "reference_camera" ? PlaceRetrieval::kReferenceCamera
                                                            : PlaceRetrieval::kUnified;
  o.candidates = config.loop.candidates;
  o.verifier.min_inliers = config.loop.min_inliers;
  o.verifier.pnp.max_iterations = config.loop.ransac_iterations;
  o.verifier.pnp.seed = static_cast<uint64_t>(config.run.seed);
  o.verifier.ba.scale_factor = config.features.scale_factor;
  // A wall-clock cap would make the result depend on the machine's load.
  if (deterministic) o.verifier.ba.max_solver_time_s = std::numeric_limits<double>::max();
  return o;
}

int relocalizer_levels_up(const RelocalizerOptions& options, const Vocabulary& vocabulary) {
  if (options.direct_index_levels_up > 0) return options.direct_index_levels_up;
  return std::max(1, vocabulary.levels() - 1);
}

std::size_t compute_place_descriptors(Map* map, const Vocabulary& vocabulary, int levels_up) {
  std::size_t n = 0;
  for (KeyFrameId id : map->keyframe_ids()) {
    compute_keyframe_descriptors(vocabulary, map->keyframe(id), levels_up);
    ++n;
  }
  return n;
}

Relocalizer::Relocalizer(const Map& map, const Rig& rig, const FeatureFrontend& frontend,
                         const Vocabulary& vocabulary, const RelocalizerOptions& options)
    : map_(map),
      vocabulary_(vocabulary),
      options_(options),
      levels_up_(relocalizer_levels_up(options, vocabulary)),
      database_(vocabulary.scoring(), options.retrieval),
      verifier_(frontend, rig, options.verifier) {
  if (options.candidates < 1) throw Error("relocalizer: candidates must be >= 1");
  if (map.num_keyframes() == 0) throw Error("relocalizer: the map has no keyframes");
  for (KeyFrameId id : map.keyframe_ids()) {
    const KeyFrame& kf = *map.keyframe(id);
    if (kf.cameras.size() != rig.size()) {
      throw Error("relocalizer: keyframe " + std::to_string(id) + " has " + std::to_string(kf.cameras.size()) +
                  " cameras, the rig " + std::to_string(rig.size()));
    }
    database_.add(kf);
  }
}

RelocalizationAttempt Relocalizer::relocalize(std::vector<FeatureSet>* cameras) const {
  const auto t0 = std::chrono::steady_clock::now();
  RelocalizationAttempt out;
  auto finish = [&](std::string reason) {
    out.reason = std::move(reason);
    out.success = out.reason.empty();
    out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  const GlobalDescriptor unified = transform_and_unify(vocabulary_, cameras, levels_up_);
  const GlobalDescriptor query = database_.query_descriptor(*cameras, unified);
  if (query.empty()) {
    return finish(options_.retrieval == PlaceRetrieval::kReferenceCamera
                      ? "camera 0 has no features to query with"
                      : "no camera has features to query with");
  }
  const std::vector<PlaceCandidate> candidates = database_.relocalization_candidates(map_, query, options_.query);
  out.num_candidates = candidates.size();
  if (candidates.empty()) return finish("no place candidates");
  std::string last_reason;
  for (const PlaceCandidate& c : candidates) {
    if (out.num_verified >= static_cast<std::size_t>(options_.candidates)) break;
    ++out.num_verified;
    LoopVerification v = verifier_.verify_frame(map_, *cameras, c.keyframe);
    if (v.accepted) {
      out.T_w_b = v.T_w_b;
      out.keyframe = c.keyframe;
      out.num_inliers = v.num_inliers;
      out.inliers_per_camera = std::move(v.inliers_per_camera);
      out.matches = std::move(v.matches);
      return finish("");
    }
    if (v.num_inliers >= out.num_inliers) {
      out.num_inliers = v.num_inliers;
      out.keyframe = c.keyframe;
      out.inliers_per_camera = v.inliers_per_camera;
    }
    last_reason = "keyframe " + std::to_string(c.keyframe) + ": " + v.reason;
  }
  return finish(std::to_string(out.num_verified) + " candidate(s) rejected, last " + last_reason);
}

}  // namespace geoflow
