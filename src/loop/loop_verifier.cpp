#include "loop/loop_verifier.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <utility>

#include "backend/motion_only_ba.h"
#include "common/error.h"
#include "features/matcher.h"
#include "features/orb/bow_vector.h"

namespace geoflow {
namespace {

// Query keypoint (camera, keypoint) matched to `point`, found at keypoint map_keypoint of camera
// map_camera of keyframe map_keyframe.
struct RawMatch {
  int camera = 0;
  int keypoint = 0;
  MapPointId point = kNoMapPoint;
  double distance = 0.0;
  KeyFrameId map_keyframe = kNoKeyFrame;
  int map_camera = 0;
  int map_keypoint = 0;
};

// Each query keypoint and each (query camera, point) pair at most once, closest first. The same
// point is found through several local keyframes; a point may still match in several cameras.
std::vector<RawMatch> unique_matches(std::vector<RawMatch> raw) {
  std::sort(raw.begin(), raw.end(), [](const RawMatch& a, const RawMatch& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    if (a.camera != b.camera) return a.camera < b.camera;
    if (a.keypoint != b.keypoint) return a.keypoint < b.keypoint;
    return a.point < b.point;
  });
  std::set<std::pair<int, int>> used_keypoints;
  std::set<std::pair<int, MapPointId>> used_points;
  std::vector<RawMatch> out;
  for (const RawMatch& m : raw) {
    if (used_keypoints.count({m.camera, m.keypoint}) || used_points.count({m.camera, m.point})) continue;
    used_keypoints.insert({m.camera, m.keypoint});
    used_points.insert({m.camera, m.point});
    out.push_back(m);
  }
  return out;
}

// Descriptor matches inside shared vocabulary nodes, every camera of the `local` keyframes
// against every query camera (pooled: any query camera may see any camera's point), with the
// strict threshold, ratio test and per-camera-pair rotation check.
std::vector<RawMatch> bow_matches(const Map& map, const FeatureFrontend& frontend, const LoopVerifierOptions& options,
                                  const std::vector<const FeatureSet*>& query, const std::vector<KeyFrameId>& local) {
  const DistanceThresholds thresholds = frontend.distance_thresholds();
  std::vector<RawMatch> raw;
  for (KeyFrameId id : local) {
    const KeyFrame* kf = map.keyframe(id);
    if (kf == nullptr || kf->bad) continue;
    for (std::size_t c = 0; c < kf->cameras.size(); ++c) {
      const KeyFrameCamera& kc = kf->cameras[c];
      const BowFeatureIndex& kf_nodes = kc.features.global.bow_features;
      if (kf_nodes.empty()) continue;  // never transformed: nothing to guide the matching
      for (std::size_t i = 0; i < query.size(); ++i) {
        const FeatureSet& q = *query[i];
        const BowFeatureIndex& q_nodes = q.global.bow_features;
        if (q.empty() || q_nodes.empty()) continue;
        std::vector<Match> pair_matches;
        auto a = kf_nodes.begin();
        auto b = q_nodes.begin();
        while (a != kf_nodes.end() && b != q_nodes.end()) {
          if (a->first < b->first) {
            ++a;
            continue;
          }
          if (b->first < a->first) {
            ++b;
            continue;
          }
          for (int ia : a->second) {
            if (ia < 0 || static_cast<std::size_t>(ia) >= kc.point_ids.size()) continue;
            const MapPoint* mp = map.point(kc.point_ids[static_cast<std::size_t>(ia)]);
            if (mp == nullptr || mp->bad) continue;
            const cv::Mat d = mp->descriptor.empty() ? kc.features.descriptors.row(ia) : mp->descriptor;
            double best = std::numeric_limits<double>::infinity(), second = best;
            int best_b = -1;
            for (int ib : b->second) {
              const double dist = frontend.descriptor_distance(d, q.descriptors.row(ib));
              if (dist < best) {
                second = best;
                best = dist;
                best_b = ib;
              } else if (dist < second) {
                second = dist;
              }
            }
            if (best_b >= 0 && best <= thresholds.strict && best < options.bow_ratio * second) {
              pair_matches.push_back({ia, best_b, static_cast<float>(best)});
            }
          }
          ++a;
          ++b;
        }
        if (options.check_orientation) pair_matches = filter_by_orientation(kc.features, q, pair_matches);
        for (const Match& m : pair_matches) {
          raw.push_back({static_cast<int>(i), m.train, kc.point_ids[static_cast<std::size_t>(m.query)],
                         static_cast<double>(m.distance), id, static_cast<int>(c), m.query});
        }
      }
    }
  }
  return unique_matches(std::move(raw));
}

const Keypoint& keypoint_of(const std::vector<const FeatureSet*>& query, int camera, int keypoint) {
  return query[static_cast<std::size_t>(camera)]->keypoints[static_cast<std::size_t>(keypoint)];
}

double scale_factor_of(const std::vector<const FeatureSet*>& query, double fallback) {
  for (const FeatureSet* q : query) {
    if (!q->empty()) return q->scale_factor;
  }
  return fallback;
}

// Fills the verification's time and verdict.
LoopVerification finish(LoopVerification out, std::string reason, std::chrono::steady_clock::time_point t0) {
  out.reason = std::move(reason);
  out.accepted = out.reason.empty();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

LoopVerifier::LoopVerifier(const FeatureFrontend& frontend, const Rig& rig,
                           const LoopVerifierOptions& options)
    : frontend_(frontend), rig_(rig), options_(options) {
  if (rig.size() == 0) throw Error("loop verifier: empty rig");
  if (options.min_inliers < 1 || options.local_keyframes < 1 || !(options.bow_ratio > 0.0) ||
      !(options.projection_radius_px > 0.0)) {
    throw Error(
        "loop verifier: min_inliers and local_keyframes must be >= 1, bow_ratio and "
        "projection_radius_px > 0");
  }
}

LoopVerification LoopVerifier::verify_keyframe(const Map& map, KeyFrameId query, KeyFrameId candidate) const {
  const KeyFrame* kf = map.keyframe(query);
  if (kf == nullptr) throw Error("loop verifier: unknown query keyframe " + std::to_string(query));
  std::vector<const FeatureSet*> cameras;
  for (const KeyFrameCamera& c : kf->cameras) cameras.push_back(&c.features);
  return verify(map, cameras, candidate, query);
}

LoopVerification LoopVerifier::verify_frame(const Map& map, const std::vector<FeatureSet>& query_cameras,
                                            KeyFrameId candidate) const {
  std::vector<const FeatureSet*> cameras;
  for (std::size_t k = 0; k < query_cameras.size(); ++k) {
    const FeatureSet& f = query_cameras[k];
    if (!f.empty() && f.global.bow_features.empty()) {
      throw Error("loop verifier: query camera " + std::to_string(k) +
                  " has features but no vocabulary direct index (transform it first)");
    }
    cameras.push_back(&f);
  }
  return verify(map, cameras, candidate, kNoKeyFrame);
}

LoopVerification LoopVerifier::verify(const Map& map, const std::vector<const FeatureSet*>& query,
                                      KeyFrameId candidate, KeyFrameId exclude) const {
  const auto t0 = std::chrono::steady_clock::now();
  if (query.size() != rig_.size()) {
    throw Error("loop verifier: the query has " + std::to_string(query.size()) + " cameras, the rig " +
                std::to_string(rig_.size()));
  }
  const KeyFrame* ckf = map.keyframe(candidate);
  if (ckf == nullptr) throw Error("loop verifier: unknown candidate keyframe " + std::to_string(candidate));
  LoopVerification out;
  out.candidate = candidate;
  out.inliers_per_camera.assign(query.size(), 0);
  if (ckf->bad) return finish(out, "the candidate keyframe is bad", t0);

  std::vector<KeyFrameId> local = map.local_keyframes(candidate, options_.local_keyframes);
  local.erase(std::remove(local.begin(), local.end(), exclude), local.end());

  // 1. Descriptor matches with the candidate's local map, pooled over the cameras.
  const std::vector<RawMatch> matches = bow_matches(map, frontend_, options_, query, local);
  out.num_descriptor_matches = static_cast<int>(matches.size());
  if (out.num_descriptor_matches < options_.min_bow_matches) {
    return finish(out, "only " + std::to_string(out.num_descriptor_matches) + " descriptor matches", t0);
  }

  // 2. Multi-camera PnP RANSAC on the pooled matches.
  std::vector<PnpCorrespondence> correspondences;
  std::vector<PointMatch> pnp_matches;
  for (const RawMatch& m : matches) {
    const Keypoint& kp = keypoint_of(query, m.camera, m.keypoint);
    PnpCorrespondence c;
    c.camera = m.camera;
    if (!rig_.model(static_cast<std::size_t>(m.camera)).unproject(kp.uv.cast<double>(), &c.bearing_c))
      continue;
    c.bearing_c.normalize();
    c.P_w = map.point(m.point)->P_w;
    correspondences.push_back(c);
    pnp_matches.push_back({m.camera, m.keypoint, m.point});
  }
  const MultiCameraPnpResult pnp = solve_multi_camera_pnp(rig_, correspondences, options_.pnp);
  if (!pnp.success) return finish(out, "PnP: " + pnp.message, t0);
  out.num_pnp_inliers = pnp.num_inliers;
  std::vector<PointMatch> current;
  for (std::size_t k = 0; k < pnp_matches.size(); ++k) {
    if (pnp.inlier[k]) current.push_back(pnp_matches[k]);
  }
  std::string reason = refine_and_extend(map, query, local, pnp.T_w_b, std::move(current), &out);
  return finish(std::move(out), std::move(reason), t0);
}

LoopVerification LoopVerifier::verify_keyframe_sim3(const Map& map, KeyFrameId query, KeyFrameId candidate) const {
  const auto t0 = std::chrono::steady_clock::now();
  const KeyFrame* qkf = map.keyframe(query);
  if (qkf == nullptr) throw Error("loop verifier: unknown query keyframe " + std::to_string(query));
  const KeyFrame* ckf = map.keyframe(candidate);
  if (ckf == nullptr) throw Error("loop verifier: unknown candidate keyframe " + std::to_string(candidate));
  if (qkf->cameras.size() != rig_.size()) {
    throw Error("loop verifier: the query has " + std::to_string(qkf->cameras.size()) + " cameras, the rig " +
                std::to_string(rig_.size()));
  }
  std::vector<const FeatureSet*> cameras;
  for (const KeyFrameCamera& c : qkf->cameras) cameras.push_back(&c.features);
  LoopVerification out;
  out.candidate = candidate;
  out.inliers_per_camera.assign(cameras.size(), 0);
  if (ckf->bad) return finish(out, "the candidate keyframe is bad", t0);

  // 1. Descriptor matches with the candidate keyframe's own points whose query keypoint has a
  //    point too: 3-D to 3-D, each side with the pixel where its keyframe sees it.
  const std::vector<RawMatch> matches = bow_matches(map, frontend_, options_, cameras, {candidate});
  out.num_descriptor_matches = static_cast<int>(matches.size());
  const SE3 T_bq_w = qkf->T_w_b.inverse(), T_bc_w = ckf->T_w_b.inverse();
  std::vector<Sim3Correspondence> correspondences;
  std::vector<PointMatch> sim3_matches;
  for (const RawMatch& m : matches) {
    const MapPointId own =
        qkf->cameras[static_cast<std::size_t>(m.camera)].point_ids[static_cast<std::size_t>(m.keypoint)];
    const MapPoint* p = own == kNoMapPoint || own == m.point ? nullptr : map.point(own);
    if (p == nullptr || p->bad) continue;
    const Keypoint& kq = keypoint_of(cameras, m.camera, m.keypoint);
    const Keypoint& kc = ckf->cameras[static_cast<std::size_t>(m.map_camera)]
                             .features.keypoints[static_cast<std::size_t>(m.map_keypoint)];
    Sim3Correspondence c;
    c.P_1 = T_bq_w * p->P_w;
    c.P_2 = T_bc_w * map.point(m.point)->P_w;
    c.camera_1 = m.camera;
    c.uv_1 = kq.uv.cast<double>();
    c.octave_1 = kq.octave;
    c.camera_2 = m.map_camera;
    c.uv_2 = kc.uv.cast<double>();
    c.octave_2 = kc.octave;
    correspondences.push_back(c);
    sim3_matches.push_back({m.camera, m.keypoint, m.point});
  }
  if (static_cast<int>(correspondences.size()) < options_.min_bow_matches) {
    return finish(out,
                  "only " + std::to_string(correspondences.size()) + " descriptor matches between map points (of " +
                      std::to_string(out.num_descriptor_matches) + " matches)",
                  t0);
  }

  // 2. Sim(3) RANSAC and refinement: the query body in the candidate's body frame, with scale.
  Sim3SolverOptions sim3 = options_.sim3;
  sim3.scale_factor = scale_factor_of(cameras, sim3.scale_factor);
  const Sim3SolverResult solved = solve_sim3(rig_, correspondences, sim3);
  if (!solved.success) return finish(out, "Sim(3): " + solved.message, t0);
  out.num_pnp_inliers = solved.num_inliers;
  out.scale = solved.S_2_1.scale;
  std::vector<PointMatch> current;
  for (std::size_t k = 0; k < sim3_matches.size(); ++k) {
    if (solved.inlier[k]) current.push_back(sim3_matches[k]);
  }
  // The rigid part places the query next to the candidate at the candidate's scale; the query's
  // own points are `scale` times farther from it there (what the loop correction applies).
  const SE3 T_w_b = ckf->T_w_b * solved.S_2_1.T_target_source;

  // 3. Guided matching of the candidate's local map with that pose, BA, gamma.
  std::vector<KeyFrameId> local = map.local_keyframes(candidate, options_.local_keyframes);
  local.erase(std::remove(local.begin(), local.end(), query), local.end());
  std::string reason = refine_and_extend(map, cameras, local, T_w_b, std::move(current), &out);
  return finish(std::move(out), std::move(reason), t0);
}

std::string LoopVerifier::refine_and_extend(const Map& map, const std::vector<const FeatureSet*>& query,
                                            const std::vector<KeyFrameId>& local, const SE3& T_w_b_start,
                                            std::vector<PointMatch> current, LoopVerification* out) const {
  SE3 T_w_b = T_w_b_start;
  // Motion-only BA on the current matches; keeps its inliers.
  BaOptions ba = options_.ba;
  ba.scale_factor = scale_factor_of(query, ba.scale_factor);
  auto refine = [&](std::vector<PointMatch>* ms) {
    if (ms->empty()) return;
    MotionOnlyBaProblem problem;
    problem.rig = &rig_;
    problem.frame.T_w_b = T_w_b;
    for (const PointMatch& m : *ms) {
      const Keypoint& kp = keypoint_of(query, m.camera, m.keypoint);
      MotionOnlyObservation ob;
      ob.camera = m.camera;
      ob.P_w = map.point(m.point)->P_w;
      ob.uv = kp.uv.cast<double>();
      ob.octave = kp.octave;
      problem.observations.push_back(ob);
    }
    const MotionOnlyBaReport report = motion_only_bundle_adjustment(&problem, ba);
    T_w_b = problem.frame.T_w_b;
    std::vector<PointMatch> kept;
    for (std::size_t k = 0; k < ms->size(); ++k) {
      if (!report.outlier[k]) kept.push_back((*ms)[k]);
    }
    *ms = std::move(kept);
  };
  refine(&current);

  // Guided matching: the local map's points projected into every query camera.
  ProjectionSearchOptions search;
  search.radius_px = options_.projection_radius_px;
  search.max_view_angle_rad = options_.max_view_angle_rad;
  search.ratio = options_.projection_ratio;
  search.max_distance = frontend_.distance_thresholds().loose;
  out->num_projection_matches +=
      search_by_projection(map, rig_, frontend_, query, map.points_seen_by(local), T_w_b, search, &current);
  refine(&current);

  std::sort(current.begin(), current.end(), [](const PointMatch& a, const PointMatch& b) {
    return a.camera != b.camera ? a.camera < b.camera : a.keypoint < b.keypoint;
  });
  for (const PointMatch& m : current) ++out->inliers_per_camera[static_cast<std::size_t>(m.camera)];
  out->num_inliers = static_cast<int>(current.size());
  out->matches = std::move(current);
  out->T_w_b = T_w_b;
  if (out->num_inliers < options_.min_inliers) {
    return "only " + std::to_string(out->num_inliers) + " inliers (< " + std::to_string(options_.min_inliers) + ")";
  }
  return "";
}

}  // namespace geoflow
