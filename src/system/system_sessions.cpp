// The System's multi-session side: relocalization into the current map after a tracking loss
// (before a new map is started), runs that continue a loaded map, and the IMU kept for them.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <mutex>

#include "common/error.h"
#include "features/orb/vocabulary_io.h"
#include "system/system_impl.h"

namespace geoflow {

void System::Impl::load_place_vocabulary() {
  if (sessions.vocabulary) {
    vocabulary = sessions.vocabulary;
    return;
  }
  if (config.loop.vocabulary.empty()) return;  // warned at the first loss that needs it
  vocabulary = std::make_shared<const Vocabulary>(load_vocabulary(config.loop.vocabulary));
}

void System::Impl::set_up_relocalization() {
  if (!vocabulary) return;
  const RelocalizerOptions options = run_relocalizer_options(config, *vocabulary, deterministic, loop != nullptr);
  const int border = tracker->options().border_px;
  relocalizer = std::make_unique<RunRelocalizer>(vocabulary, *frontend, rig, options, border);
  merge_finder = std::make_unique<RunRelocalizer>(vocabulary, *frontend, rig, options, border);
}

void System::Impl::adopt_loaded_map(std::unique_ptr<Map> loaded) {
  if (!loaded) throw Error("system: no loaded map");
  if (!relocalizer) {
    throw Error("system: continuing a saved map needs a vocabulary (the map's own, loop.vocabulary, or geoflow run "
                "--vocabulary) to relocalize into it");
  }
  if (loaded->num_keyframes() == 0) throw Error("system: the loaded map has no keyframes");
  if (started) throw Error("system: a map can only be loaded before the first frame");
  loaded->set_rig(rig);
  // Place descriptors are not saved: recompute them all with the vocabulary of this run.
  compute_place_descriptors(loaded.get(), *vocabulary, relocalizer_levels_up(relocalizer->options(), *vocabulary));
  const bool inertial = loaded->inertial();  // an IMU initialisation ran on it
  const bool metric = inertial || rig->size() > 1 || setup.use_depth;
  stats.sessions.loaded_map = true;
  stats.sessions.loaded_keyframes = loaded->num_keyframes();
  maps.front() = std::move(loaded);
  map_inertial.front() = inertial && setup.use_imu;
  tracker->start_new_map(map());
  mapping->continue_in_map(map(), 0, metric, inertial && setup.use_imu);
  mapping->hold_initializer(true);
  if (loop) {
    // The loaded keyframes join the place database, so loops close on them.
    loop->switch_map(map());
    for (KeyFrameId id : map()->keyframe_ids()) loop->on_keyframe(id);
  }
  loaded_map = true;
  awaiting_relocalization = true;
  spdlog::info("system: continuing a saved map ({} keyframes, {} points{}): relocalizing into it",
               map()->num_keyframes(), map()->num_points(), inertial ? ", gravity-aligned" : "");
}

bool System::Impl::wants_relocalization(TrackingState state) const {
  if (!relocalizer) return false;
  if (state == TrackingState::kLost) return true;  // coasting on the IMU: every frame
  const bool deferred = state == TrackingState::kNeedsNewMap ||
                        (awaiting_relocalization && state == TrackingState::kNotInitialized);
  return deferred && failed_relocalizations < sessions.relocalization_patience_frames;
}

void System::Impl::remember_imu(const ImuSamples& samples, int64_t t_ns) {
  if (!setup.use_imu || !relocalizer) return;
  for (const ImuSample& s : samples) {
    if (recent_imu.empty() || s.t_ns > recent_imu.back().t_ns) recent_imu.push_back(s);
  }
  const auto keep = std::find_if(recent_imu.begin(), recent_imu.end(),
                                 [&](const ImuSample& s) { return s.t_ns >= t_ns - kRecentImuNs; });
  if (keep != recent_imu.begin() && keep != recent_imu.end()) recent_imu.erase(recent_imu.begin(), keep - 1);
}

void System::Impl::adopt_loop_vocabulary() {
  if (!loop || !relocalizer) return;
  std::shared_ptr<const Vocabulary> adapted = loop->vocabulary();
  if (!adapted || adapted == vocabulary) return;
  vocabulary = adapted;
  const int levels_up = run_relocalizer_options(config, *vocabulary, deterministic, true).direct_index_levels_up;
  relocalizer->set_vocabulary(vocabulary, levels_up);
  merge_finder->set_vocabulary(vocabulary, levels_up);
}

bool System::Impl::try_relocalization(TrackingResult* result, KeyFrameId* keyframe) {
  *keyframe = kNoKeyFrame;
  adopt_loop_vocabulary();
  Stopwatch attempt_clock;
  // A full extraction (more keypoints than the tracker keeps) for the query; the inliers then
  // become links of the tracker's own keypoints at the same places.
  std::vector<FeatureSet> cameras = relocalizer->extract(result->frame);
  const bool has_features =
      std::any_of(cameras.begin(), cameras.end(), [](const FeatureSet& f) { return !f.empty(); });
  RelocalizationAttempt attempt = relocalizer->relocalize(map(), &cameras);
  attempt.ms = attempt_clock.elapsed_ms();  // the extraction included
  ++stats.sessions.relocalization_attempts;
  stats.sessions.relocalization_ms.add(attempt.ms);
  if (!attempt.success) {
    if (has_features && awaiting_relocalization) ++failed_relocalizations;
    spdlog::debug("system: frame {}: relocalization failed in {:.1f} ms: {}", result->frame.index, attempt.ms,
                  attempt.reason);
    return false;
  }
  ++stats.sessions.relocalization_successes;

  Frame f = result->frame;
  f.T_w_b = attempt.T_w_b;
  f.reference_keyframe = attempt.keyframe;
  const int links = transfer_matches(attempt.matches, cameras, kTransferRadiusPx, &f);
  // Velocity from the IMU coasting state (it carried the trajectory through the loss), else
  // unknown; the bias is the newest keyframe's (the same IMU: it drifts slowly).
  const bool map_inertial = setup.use_imu && mapping->imu_initialized();
  NavState coasted;
  const bool velocity_known = map_inertial && coast_state_at(f.t_ns, &coasted);
  f.v_w = velocity_known ? Eigen::Vector3d(maps_to_output.back().rotation().transpose() * coasted.v_w)
                         : Eigen::Vector3d::Zero();
  f.imu_from_keyframe.reset();
  {
    std::lock_guard<std::mutex> lock(map()->update_mutex());
    const KeyFrame* newest = map()->keyframe(map()->newest_keyframe());
    if (newest != nullptr) {
      f.bias = newest->bias;
      // The IMU ran on through the loss: the new keyframe keeps its edge to the newest one.
      if (setup.use_imu && f.t_ns > newest->t_ns && f.t_ns - newest->t_ns <= kRecentImuNs) {
        try {
          PreintegratedImu preintegration(newest->bias, noise);
          preintegration.add_samples(recent_imu, newest->t_ns, f.t_ns);
          f.imu_from_keyframe = preintegration;
        } catch (const Error&) {
          // the IMU does not cover the interval: no edge
        }
      }
    }
  }
  tracker->initialize_from(f, velocity_known);
  imu_resume_at_next_keyframe = map_inertial && !velocity_known;
  const MappingLink::InsertReport report = mapping->insert_keyframe(f);
  if (report.inserted) {
    *keyframe = report.id;
    f.reference_keyframe = report.id;
    if (loop) loop->on_keyframe(report.id);
  }
  spdlog::info("system: frame {}: relocalized in map {} at keyframe {} ({} inliers, {} on tracked keypoints, {:.1f} ms){}",
               f.index, maps.size() - 1, attempt.keyframe, attempt.num_inliers, links, attempt.ms,
               imu_resume_at_next_keyframe ? "; velocity unknown: IMU prediction resumes after the next keyframe" : "");
  if (loaded_map && maps.size() == 1 && !stats.sessions.relocalized_into_loaded_map) {
    stats.sessions.relocalized_into_loaded_map = true;
    stats.sessions.first_relocalization_s = 1e-9 * static_cast<double>(f.t_ns - first_t_ns);
  }
  result->state = TrackingState::kTracking;
  result->frame = std::move(f);
  result->keyframe = KeyframeDecision();
  awaiting_relocalization = false;
  failed_relocalizations = 0;
  return true;
}

void System::Impl::on_needs_new_map() {
  if (!relocalizer) {
    if (!warned_no_relocalization) {
      spdlog::warn("system: no loop.vocabulary: a tracking loss starts a new map without relocalization");
      warned_no_relocalization = true;
    }
    start_new_map();
    return;
  }
  if (failed_relocalizations < sessions.relocalization_patience_frames) {
    if (!awaiting_relocalization && has_last_output_pose) {
      spdlog::info("system: tracking lost for longer than {} s: relocalizing into map {}",
                   tracker->options().max_coast_s, maps.size() - 1);
    }
    awaiting_relocalization = true;
    return;
  }
  start_new_map();
}

}  // namespace geoflow
