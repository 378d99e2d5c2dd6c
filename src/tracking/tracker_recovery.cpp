// The tracker's answers to a poor prediction and to a failed frame: a pose from the flowed
// map-point tracks alone when they disagree with the prediction, and the re-search of the local
// map (by projection in a window grown by the motion, then without a pose prior) before a frame
// is declared lost.
#include <algorithm>
#include <cmath>

#include "backend/multi_camera_pnp.h"
#include "tracking/stage1_tracker.h"
#include "tracking/stage2_tracker.h"
#include "tracking/tracker.h"
#include "tracking/tracker_work.h"

namespace geoflow {
namespace {

// The flow's pose replaces the prediction only with at least this share of the flowed tracks as
// inliers: with fewer, the flow itself is mostly wrong (blur) and the consensus may be a
// coincidence of a few. Descriptor matches of a recovery may be mostly wrong (repeated texture,
// a wide window): their pose is verified by the guided re-search and motion-only BA instead.
constexpr double kMinFlowInlierRatio = 0.5;

double focal_px(const CameraModel& model) {
  const std::vector<double> k = model.intrinsics();
  return k.empty() ? 500.0 : std::max(1.0, k[0]);
}

}  // namespace

MultiCameraPnpResult Tracker::solve_pnp(const std::vector<PnpCorrespondence>& correspondences,
                                        double min_inlier_ratio, uint64_t seed) const {
  MultiCameraPnpOptions po;
  double f = 0.0;
  for (std::size_t k = 0; k < rig_.size(); ++k) f = std::max(f, focal_px(rig_.model(k)));
  po.max_angle_rad = options_.reprojection_threshold_px / f;
  po.min_inliers = options_.min_tracked_total;
  po.max_iterations = 300;
  po.seed = seed;
  MultiCameraPnpResult r = solve_multi_camera_pnp(rig_, correspondences, po);
  if (r.success && r.num_inliers < min_inlier_ratio * static_cast<double>(correspondences.size())) {
    r.success = false;
    r.message = "too few inliers";
  }
  return r;
}

bool Tracker::repredict_from_flow(TrackerFrameContext* ctx, std::vector<TrackerCameraWork>* work,
                                  uint64_t seed) const {
  TrackerFrameContext& c = *ctx;
  const double radius = c.lost ? options_.lost_search_radius_px : options_.search_radius_px;
  std::vector<PnpCorrespondence> corr;
  int agreeing = 0;
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    const TrackerCameraWork& w = (*work)[k];
    const FrameCamera& pc = last_.cameras[k];
    for (std::size_t i = 0; i < pc.size(); ++i) {
      if (!w.ok[i] || pc.point_ids[i] == kNoMapPoint) continue;
      const LocalMapPoint* p = c.local.find(pc.point_ids[i]);
      if (p == nullptr) continue;
      PnpCorrespondence pc_i;
      pc_i.camera = static_cast<int>(k);
      if (!rig_.model(k).unproject(w.flowed_uv[i].cast<double>(), &pc_i.bearing_c)) continue;
      pc_i.bearing_c.normalize();
      pc_i.P_w = p->P_w;
      corr.push_back(pc_i);
      if (w.guided[i] && !w.guide_failed[i] && within_search_radius(w.flowed_uv[i], w.predicted[i], radius))
        ++agreeing;
    }
  }
  // The prediction stands while most flowed map-point tracks end near it.
  const int n = static_cast<int>(corr.size());
  if (n < options_.min_tracked_total || agreeing >= kMinFlowInlierRatio * n) return false;
  const MultiCameraPnpResult r = solve_pnp(corr, kMinFlowInlierRatio, seed);
  if (!r.success) return false;

  c.pred.T_w_b = r.T_w_b;
  c.rotation_known = true;
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    TrackerCameraWork& w = (*work)[k];
    const FrameCamera& pc = last_.cameras[k];
    std::vector<Eigen::Vector2f> seeds;
    std::vector<uint8_t> guided;
    guided_flow_seeds(rig_, k, c.pred.T_w_b, c.local, pc.point_ids, w.fallback, &seeds, &guided,
                      &w.predicted);
    for (std::size_t i = 0; i < pc.size(); ++i) {
      // The flow result (guided or not) is judged against the new prediction in the bounded
      // search, like a guided track's.
      w.guided[i] = guided[i];
      w.guide_failed[i] = 0;
    }
  }
  return true;
}

namespace {

// One local-map point found again in a camera: the detection and the point.
struct RecoveredMatch {
  int camera = 0;
  int detection = 0;
  int local_index = 0;
};

// Where a recovered match lands on an existing track (within this many pixels) it links that
// track instead of starting a new one, so the track goes on.
constexpr double kSameTrackPx = 2.0;

}  // namespace

bool Tracker::recover_tracking(const MultiFrame& input, TrackerFrameContext* ctx,
                               std::vector<TrackerCameraWork>* work, TrackingResult* result) {
  TrackerFrameContext& c = *ctx;
  if (!c.mapped || c.good || c.local.size() == 0) return false;
  const std::size_t nc = rig_.size();
  const std::vector<LocalMapPoint>& points = c.local.points();
  const double max_distance = frontend_.descriptor_kind() == DescriptorKind::kBinary256
                                  ? static_cast<double>(options_.descriptor_max_distance)
                                  : frontend_.distance_thresholds().loose;

  // Detections over the whole image: the tracks' own masks would hide the map's points.
  std::vector<FeatureSet> full(nc);
  for_each_camera([&](std::size_t k) { trackers_[k].detect(frontend_, {}, &full[k]); });

  // Search by projection at T_w_b in windows of radius_px.
  const auto by_projection = [&](const SE3& T_w_b, double radius_px) {
    std::vector<RecoveredMatch> out;
    for (std::size_t k = 0; k < nc; ++k) {
      const std::vector<ProjectedPoint> projected =
          project_local_points(rig_, k, T_w_b, c.local, {}, trackers_[k].valid_mask());
      for (const auto& [q, d] : reattach_by_descriptor(frontend_, c.local, projected, full[k], radius_px,
                                                       max_distance, options_.descriptor_ratio)) {
        out.push_back({static_cast<int>(k), d, projected[q].local_index});
      }
    }
    return out;
  };
  // Descriptor matching of every detection against every local-map point: no pose needed.
  const auto without_prior = [&]() {
    FeatureSet map_features;
    std::vector<int> rows;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const cv::Mat& d = points[i].descriptor;
      if (d.empty() || full.empty() || d.type() != full[0].descriptors.type()) continue;
      map_features.descriptors.push_back(d.row(0));
      map_features.keypoints.emplace_back();
      rows.push_back(static_cast<int>(i));
    }
    map_features.kind = frontend_.descriptor_kind();
    MatchOptions mo;
    mo.ratio = options_.descriptor_ratio;
    mo.cross_check = true;
    mo.max_distance = max_distance;
    std::vector<RecoveredMatch> out;
    if (map_features.empty()) return out;
    for (std::size_t k = 0; k < nc; ++k) {
      if (full[k].empty()) continue;
      for (const Match& m : frontend_.match(full[k], map_features, mo))
        out.push_back({static_cast<int>(k), m.query, rows[m.train]});
    }
    return out;
  };
  const auto to_pnp = [&](const std::vector<RecoveredMatch>& matches) {
    std::vector<PnpCorrespondence> corr;
    for (const RecoveredMatch& m : matches) {
      PnpCorrespondence pc;
      pc.camera = m.camera;
      if (!rig_.model(m.camera).unproject(full[m.camera].keypoints[m.detection].uv.cast<double>(),
                                          &pc.bearing_c))
        continue;
      pc.bearing_c.normalize();
      pc.P_w = points[m.local_index].P_w;
      corr.push_back(pc);
    }
    return corr;
  };

  // The window grows with the image motion the prediction implies (its error grows with it).
  std::vector<float> motion;
  for (const TrackerCameraWork& w : *work) {
    for (std::size_t i = 0; i < w.prev_uv.size() && i < w.fallback.size(); ++i)
      motion.push_back((w.fallback[i] - w.prev_uv[i]).norm());
  }
  double motion_px = 0.0;
  if (!motion.empty()) {
    std::nth_element(motion.begin(), motion.begin() + motion.size() / 2, motion.end());
    motion_px = motion[motion.size() / 2];
  }
  const double wide_radius = options_.lost_search_radius_px + motion_px;

  const uint64_t seed = mix_seed(options_.seed, input.index, 1000);
  std::vector<RecoveredMatch> matches;
  SE3 first_pose;
  bool found = false;
  for (int attempt = 0; attempt < 2 && !found; ++attempt) {
    const std::vector<RecoveredMatch> candidates =
        attempt == 0 ? by_projection(c.pred.T_w_b, wide_radius) : without_prior();
    const std::vector<PnpCorrespondence> corr = to_pnp(candidates);
    if (static_cast<int>(corr.size()) < options_.min_tracked_total) continue;
    const MultiCameraPnpResult r = solve_pnp(corr, 0.0, seed + static_cast<uint64_t>(attempt));
    if (!r.success) continue;
    first_pose = r.T_w_b;
    // The guided re-search at the first pose, in the normal window.
    matches = by_projection(first_pose, options_.descriptor_search_radius_px);
    found = static_cast<int>(matches.size()) >= options_.min_tracked_total;
    result->recovery = attempt == 0 ? "projection" : "descriptors";
  }
  if (!found) {
    result->recovery = "failed";
    return false;
  }

  // The matches replace the frame's map links: on an existing track where one lands on it,
  // as a new track elsewhere.
  for (std::size_t k = 0; k < nc; ++k) {
    TrackerCameraWork& w = (*work)[k];
    std::fill(w.point_ids.begin(), w.point_ids.end(), kNoMapPoint);
  }
  for (const RecoveredMatch& m : matches) {
    TrackerCameraWork& w = (*work)[m.camera];
    const Keypoint& kp = full[m.camera].keypoints[m.detection];
    const MapPointId pid = points[m.local_index].id;
    int existing = -1;
    double best = kSameTrackPx;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const double d = (w.keypoints[i].uv - kp.uv).norm();
      if (d <= best && w.point_ids[i] == kNoMapPoint) {
        best = d;
        existing = static_cast<int>(i);
      }
    }
    if (existing >= 0) {
      w.point_ids[existing] = pid;
      w.prediction_error[existing] = 0.0f;
      if (w.track_ids[existing] >= 0) dropped_links_.erase(w.track_ids[existing]);
    } else {
      w.add(kp, -1, pid, -1, 0.0f);
    }
    w.visible.push_back(pid);
    ++result->cameras[m.camera].recovered;
  }
  c.pred.T_w_b = first_pose;
  c.estimate = c.pred;
  c.rotation_known = true;
  run_motion_ba(input, ctx, work, result);
  if (!c.good) result->recovery = "failed";
  return c.good;
}

}  // namespace geoflow
