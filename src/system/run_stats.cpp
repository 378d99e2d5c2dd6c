#include "system/run_stats.h"

#include <cstdio>

namespace geoflow {
namespace {

nlohmann::json timing_json(const SeriesSummary& s) {
  return {{"count", s.count}, {"mean_ms", s.mean},   {"median_ms", s.median},
          {"p95_ms", s.p95},  {"max_ms", s.max},     {"total_ms", s.total}};
}

nlohmann::json count_json(const std::string& camera, const SeriesSummary& s) {
  return {{"camera", camera}, {"mean", s.mean}, {"median", s.median},
          {"p95", s.p95},     {"min", s.min},   {"max", s.max}};
}

SeriesSummary stage_summary(const RunStats& stats, const std::string& name) {
  auto it = stats.stage_ms.find(name);
  return it == stats.stage_ms.end() ? SeriesSummary() : it->second.summary();
}

}  // namespace

nlohmann::json to_json(const RunStats& stats) {
  nlohmann::json j;
  j["mode"] = stats.mode;
  j["deterministic"] = stats.deterministic;
  j["cameras"] = stats.camera_names;
  j["frames"] = stats.frames;
  j["frames_with_pose"] = stats.frames_with_pose;
  j["frames_lost"] = stats.frames_lost;
  j["tracking_losses"] = stats.tracking_losses;
  j["maps"] = stats.maps;
  j["keyframes"] = stats.keyframes;
  j["keyframes_created"] = stats.keyframes_created;
  j["points"] = stats.points;
  j["wall_s"] = stats.wall_s;
  j["frames_per_second"] = stats.frames_per_second();
  nlohmann::json stages = nlohmann::json::object();
  for (const std::string& name : stage_names()) stages[name] = timing_json(stage_summary(stats, name));
  j["stages"] = stages;
  j["ms_per_frame"] = timing_json(stage_summary(stats, "frame"));
  nlohmann::json per_minute = nlohmann::json::array();
  for (const Series& minute : stats.tracking_cpu_per_minute) per_minute.push_back(timing_json(minute.summary()));
  j["tracking_cpu_per_minute"] = per_minute;
  nlohmann::json stage_per_minute = nlohmann::json::object();
  for (const auto& [name, minutes] : stats.stage_cpu_per_minute) {
    nlohmann::json list = nlohmann::json::array();
    for (const Series& minute : minutes) list.push_back(timing_json(minute.summary()));
    stage_per_minute[name] = list;
  }
  j["tracking_stage_cpu_per_minute"] = stage_per_minute;
  j["keyframes_per_minute"] = stats.keyframes_per_minute;
  j["points_per_minute"] = stats.points_per_minute;
  nlohmann::json features = nlohmann::json::array();
  nlohmann::json points = nlohmann::json::array();
  for (std::size_t k = 0; k < stats.camera_names.size(); ++k) {
    const SeriesSummary f = k < stats.tracked_features.size() ? stats.tracked_features[k].summary() : SeriesSummary();
    const SeriesSummary p = k < stats.tracked_points.size() ? stats.tracked_points[k].summary() : SeriesSummary();
    features.push_back(count_json(stats.camera_names[k], f));
    points.push_back(count_json(stats.camera_names[k], p));
  }
  j["tracked_features"] = features;
  j["tracked_points"] = points;
  for (const auto& [key, series] : {std::make_pair("anchor_aligned", &stats.anchor_aligned),
                                    std::make_pair("anchor_reset", &stats.anchor_reset)}) {
    nlohmann::json per_camera = nlohmann::json::array();
    for (std::size_t k = 0; k < stats.camera_names.size(); ++k) {
      const SeriesSummary a = k < series->size() ? (*series)[k].summary() : SeriesSummary();
      per_camera.push_back(count_json(stats.camera_names[k], a));
    }
    j[key] = per_camera;
  }
  nlohmann::json status = nlohmann::json::object();
  for (const auto& [name, count] : stats.status_counts) status[name] = count;
  j["status_counts"] = status;
  nlohmann::json reasons = nlohmann::json::object();
  for (const auto& [name, count] : stats.keyframe_reasons) reasons[name] = count;
  j["keyframe_reasons"] = reasons;
  nlohmann::json recovery = nlohmann::json::object();
  for (const auto& [name, count] : stats.tracking_recovery) recovery[name] = count;
  j["tracking_recovery"] = recovery;
  const LoopRunStats& l = stats.loop;
  j["loop"] = {{"active", l.active},
               {"queries", l.queries},
               {"detected", l.detected},
               {"accepted", l.accepted},
               {"rejected", l.rejected},
               {"query_ms", timing_json(l.query_ms.summary())},
               {"correction_ms", timing_json(l.correction_ms.summary())},
               {"global_ba_ms", timing_json(l.global_ba_ms.summary())}};
  nlohmann::json closed = nlohmann::json::array();
  for (const ClosedLoop& c : l.closed) {
    closed.push_back({{"query_t_ns", c.query_t_ns},
                      {"candidate_t_ns", c.candidate_t_ns},
                      {"inliers", c.inliers},
                      {"correction_m", c.correction_m}});
  }
  j["loop"]["closed"] = closed;
  nlohmann::json adaptations = nlohmann::json::array();
  for (const VocabularyAdaptation& a : l.adaptations) {
    adaptations.push_back({{"keyframes", a.keyframes},
                           {"descriptors", a.descriptors},
                           {"levels", a.levels},
                           {"words", a.words},
                           {"train_ms", a.train_ms},
                           {"reindex_ms", a.reindex_ms}});
  }
  j["loop"]["vocabulary_adaptations"] = adaptations;
  const SessionRunStats& m = stats.sessions;
  j["sessions"] = {{"relocalization_active", m.relocalization_active},
                   {"loaded_map", m.loaded_map},
                   {"loaded_keyframes", m.loaded_keyframes},
                   {"relocalization_attempts", m.relocalization_attempts},
                   {"relocalization_successes", m.relocalization_successes},
                   {"relocalization_ms", timing_json(m.relocalization_ms.summary())},
                   {"relocalized_into_loaded_map", m.relocalized_into_loaded_map},
                   {"first_relocalization_s", m.first_relocalization_s},
                   {"merge_attempts", m.merge_attempts},
                   {"merges", m.merges},
                   {"merge_query_ms", timing_json(m.merge_query_ms.summary())},
                   {"merge_ms", timing_json(m.merge_ms.summary())}};
  return j;
}

std::string format_summary(const RunStats& stats) {
  const SeriesSummary frame = stage_summary(stats, "frame");
  const SeriesSummary tracking = stage_summary(stats, "tracking");
  char buffer[1024];
  std::snprintf(buffer, sizeof(buffer),
                "mode %s (%s)\n"
                "frames %zu (%zu with a pose, %zu lost), keyframes %zu (%zu created), points %zu, maps %zu, "
                "tracking losses %zu\n"
                "ms per frame: median %.2f  p95 %.2f  mean %.2f (tracking median %.2f  p95 %.2f); %.1f frames/s "
                "over %.1f s\n",
                stats.mode.c_str(), stats.deterministic ? "deterministic" : "realtime", stats.frames,
                stats.frames_with_pose, stats.frames_lost, stats.keyframes, stats.keyframes_created, stats.points,
                stats.maps, stats.tracking_losses, frame.median, frame.p95, frame.mean, tracking.median,
                tracking.p95, stats.frames_per_second(), stats.wall_s);
  std::string text = buffer;
  if (stats.loop.active) {
    std::snprintf(buffer, sizeof(buffer),
                  "loops: %zu queries, %zu detected, %zu accepted, %zu rejected; query median %.2f ms, "
                  "correction mean %.1f ms, global BA mean %.1f ms\n",
                  stats.loop.queries, stats.loop.detected, stats.loop.accepted, stats.loop.rejected,
                  stats.loop.query_ms.summary().median, stats.loop.correction_ms.summary().mean,
                  stats.loop.global_ba_ms.summary().mean);
    text += buffer;
  }
  const SessionRunStats& m = stats.sessions;
  if (m.loaded_map || m.relocalization_attempts > 0 || m.merges > 0) {
    std::snprintf(buffer, sizeof(buffer),
                  "sessions: %s%zu of %zu relocalizations succeeded (%.1f ms mean per attempt), %zu merges "
                  "(%.0f ms mean) after %zu merge queries (%.1f ms mean)\n",
                  m.loaded_map ? (m.relocalized_into_loaded_map ? "relocalized into the loaded map; "
                                                                : "never relocalized into the loaded map; ")
                               : "",
                  m.relocalization_successes, m.relocalization_attempts, m.relocalization_ms.summary().mean, m.merges,
                  m.merge_ms.summary().mean, m.merge_attempts, m.merge_query_ms.summary().mean);
    text += buffer;
  }
  for (std::size_t k = 0; k < stats.camera_names.size() && k < stats.tracked_features.size(); ++k) {
    const SeriesSummary f = stats.tracked_features[k].summary();
    const SeriesSummary p = k < stats.tracked_points.size() ? stats.tracked_points[k].summary() : SeriesSummary();
    std::snprintf(buffer, sizeof(buffer), "  %s: tracked features median %.0f (min %.0f), map points median %.0f\n",
                  stats.camera_names[k].c_str(), f.median, f.min, p.median);
    text += buffer;
  }
  return text;
}

}  // namespace geoflow
