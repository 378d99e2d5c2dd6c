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

struct RawMatch {
  int camera = 0;
  int keypoint = 0;
  MapPointId point = kNoMapPoint;
  double distance = 0.0;
};

// Each query keypoint and each (query camera, point) pair at most once, closest first. The same
// point is found through several local keyframes; a point may still match in several cameras.
std::vector<LoopMatch> unique_matches(std::vector<RawMatch> raw) {
  std::sort(raw.begin(), raw.end(), [](const RawMatch& a, const RawMatch& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    if (a.camera != b.camera) return a.camera < b.camera;
    if (a.keypoint != b.keypoint) return a.keypoint < b.keypoint;
    return a.point < b.point;
  });
  std::set<std::pair<int, int>> used_keypoints;
  std::set<std::pair<int, MapPointId>> used_points;
  std::vector<LoopMatch> out;
  for (const RawMatch& m : raw) {
    if (used_keypoints.count({m.camera, m.keypoint}) || used_points.count({m.camera, m.point})) continue;
    used_keypoints.insert({m.camera, m.keypoint});
    used_points.insert({m.camera, m.point});
    out.push_back({m.camera, m.keypoint, m.point});
  }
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
  auto finish = [&](std::string reason) {
    out.reason = std::move(reason);
    out.accepted = out.reason.empty();
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  if (ckf->bad) return finish("the candidate keyframe is bad");

  std::vector<KeyFrameId> local = map.local_keyframes(candidate, options_.local_keyframes);
  local.erase(std::remove(local.begin(), local.end(), exclude), local.end());
  const DistanceThresholds thresholds = frontend_.distance_thresholds();

  // 1. Descriptor matches inside shared vocabulary nodes, every local keyframe camera against
  //    every query camera (pooled: any query camera may see any camera's point).
  std::vector<RawMatch> raw;
  for (KeyFrameId id : local) {
    const KeyFrame* kf = map.keyframe(id);
    if (kf == nullptr || kf->bad) continue;
    for (const KeyFrameCamera& kc : kf->cameras) {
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
              const double dist = frontend_.descriptor_distance(d, q.descriptors.row(ib));
              if (dist < best) {
                second = best;
                best = dist;
                best_b = ib;
              } else if (dist < second) {
                second = dist;
              }
            }
            if (best_b >= 0 && best <= thresholds.strict && best < options_.bow_ratio * second) {
              pair_matches.push_back({ia, best_b, static_cast<float>(best)});
            }
          }
          ++a;
          ++b;
        }
        if (options_.check_orientation) pair_matches = filter_by_orientation(kc.features, q, pair_matches);
        for (const Match& m : pair_matches) {
          raw.push_back({static_cast<int>(i), m.train, kc.point_ids[static_cast<std::size_t>(m.query)],
                         static_cast<double>(m.distance)});
        }
      }
    }
  }
  std::vector<LoopMatch> matches = unique_matches(std::move(raw));
  out.num_descriptor_matches = static_cast<int>(matches.size());
  if (out.num_descriptor_matches < options_.min_bow_matches) {
    return finish("only " + std::to_string(out.num_descriptor_matches) + " descriptor matches");
  }

  // 2. Multi-camera PnP RANSAC on the pooled matches.
  std::vector<PnpCorrespondence> correspondences;
  std::vector<LoopMatch> pnp_matches;
  for (const LoopMatch& m : matches) {
    const Keypoint& kp =
        query[static_cast<std::size_t>(m.camera)]->keypoints[static_cast<std::size_t>(m.keypoint)];
    PnpCorrespondence c;
    c.camera = m.camera;
    if (!rig_.model(static_cast<std::size_t>(m.camera)).unproject(kp.uv.cast<double>(), &c.bearing_c))
      continue;
    c.bearing_c.normalize();
    c.P_w = map.point(m.point)->P_w;
    correspondences.push_back(c);
    pnp_matches.push_back(m);
  }
  const MultiCameraPnpResult pnp = solve_multi_camera_pnp(rig_, correspondences, options_.pnp);
  if (!pnp.success) return finish("PnP: " + pnp.message);
  out.num_pnp_inliers = pnp.num_inliers;
  std::vector<LoopMatch> current;
  for (std::size_t k = 0; k < pnp_matches.size(); ++k) {
    if (pnp.inlier[k]) current.push_back(pnp_matches[k]);
  }
  SE3 T_w_b = pnp.T_w_b;

  // Motion-only BA on the current matches; keeps its inliers.
  BaOptions ba = options_.ba;
  for (const FeatureSet* q : query) {
    if (!q->empty()) {
      ba.scale_factor = q->scale_factor;
      break;
    }
  }
  auto refine = [&](std::vector<LoopMatch>* ms) {
    if (ms->empty()) return;
    MotionOnlyBaProblem problem;
    problem.rig = &rig_;
    problem.frame.T_w_b = T_w_b;
    for (const LoopMatch& m : *ms) {
      const Keypoint& kp =
          query[static_cast<std::size_t>(m.camera)]->keypoints[static_cast<std::size_t>(m.keypoint)];
      MotionOnlyObservation ob;
      ob.camera = m.camera;
      ob.P_w = map.point(m.point)->P_w;
      ob.uv = kp.uv.cast<double>();
      ob.octave = kp.octave;
      problem.observations.push_back(ob);
    }
    const MotionOnlyBaReport report = motion_only_bundle_adjustment(&problem, ba);
    T_w_b = problem.frame.T_w_b;
    std::vector<LoopMatch> kept;
    for (std::size_t k = 0; k < ms->size(); ++k) {
      if (!report.outlier[k]) kept.push_back((*ms)[k]);
    }
    *ms = std::move(kept);
  };
  refine(&current);

  // 3. Guided matching: the local map's points projected into every query camera.
  ProjectionSearchOptions search;
  search.radius_px = options_.projection_radius_px;
  search.max_view_angle_rad = options_.max_view_angle_rad;
  search.ratio = options_.projection_ratio;
  search.max_distance = thresholds.loose;
  out.num_projection_matches +=
      search_by_projection(map, rig_, frontend_, query, map.points_seen_by(local), T_w_b, search, &current);
  refine(&current);

  std::sort(current.begin(), current.end(), [](const LoopMatch& a, const LoopMatch& b) {
    return a.camera != b.camera ? a.camera < b.camera : a.keypoint < b.keypoint;
  });
  for (const LoopMatch& m : current) ++out.inliers_per_camera[static_cast<std::size_t>(m.camera)];
  out.num_inliers = static_cast<int>(current.size());
  out.matches = std::move(current);
  out.T_w_b = T_w_b;
  if (out.num_inliers < options_.min_inliers) {
    return finish("only " + std::to_string(out.num_inliers) + " inliers (< " +
                  std::to_string(options_.min_inliers) + ")");
  }
  return finish("");
}

}  // namespace geoflow
