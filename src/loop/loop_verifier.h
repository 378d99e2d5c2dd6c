// Geometric verification of a place candidate for loop closure and relocalization: descriptor
// matches pooled over all query cameras, multi-camera PnP RANSAC (or, for a monocular map, a
// Sim(3) between the keyframes' points), motion-only BA, guided matching, BA again, gamma.
#pragma once

#include <string>
#include <vector>

#include "backend/ba_types.h"
#include "camera/rig.h"
#include "features/frontend.h"
#include "geometry/se3.h"
#include "backend/multi_camera_pnp.h"
#include "map/projection_search.h"
#include "loop/sim3_solver.h"
#include "map/map.h"

namespace geoflow {

struct LoopVerifierOptions {
  int min_inliers = 40;      // gamma: accepted when the final inliers, all cameras, reach it
  int min_bow_matches = 15;  // fewer descriptor matches: rejected before PnP
  // The candidate's local map: it and up to local_keyframes - 1 of its best covisible keyframes.
  int local_keyframes = 10;
  // Matching within shared vocabulary nodes: best distance <= the front-end's strict threshold
  // and < bow_ratio x the second best; ORB-SLAM's rotation-histogram check per camera pair.
  double bow_ratio = 0.75;
  bool check_orientation = true;
  // Guided matching: windows of this radius (pixels) around the projections of the local map
  // points, on the pyramid level predicted from the point's distance range +- 1, distance <=
  // the front-end's loose threshold, window ratio test.
  double projection_radius_px = 8.0;
  double projection_ratio = 0.9;
  // Points seen more than this far off their mean viewing direction are not searched for
  // (ORB-SLAM: 60 deg).
  double max_view_angle_rad = 60.0 * 3.14159265358979323846 / 180.0;
  MultiCameraPnpOptions pnp;
  // Monocular maps (verify_keyframe_sim3): the Sim(3) solver's options (its scale_factor, too,
  // is replaced by the query features' own).
  Sim3SolverOptions sim3;
  BaOptions ba;  // motion-only BA (its scale_factor is replaced by the query features' own)
};


struct LoopVerification {
  bool accepted = false;
  KeyFrameId candidate = kNoKeyFrame;
  SE3 T_w_b;                            // the query body pose in the map (when PnP succeeded)
  // verify_keyframe_sim3: the query's map scale relative to the candidate's (distances around
  // the query are multiplied by it when the loop is corrected); 1 for PnP verification.
  double scale = 1.0;
  int num_inliers = 0;                  // after the final BA
  std::vector<int> inliers_per_camera;  // one per query camera
  std::vector<PointMatch> matches;       // the final inliers, by camera then keypoint
  int num_descriptor_matches = 0;       // BoW-guided matches before PnP
  int num_pnp_inliers = 0;              // PnP, or Sim(3) solver inliers (verify_keyframe_sim3)
  int num_projection_matches = 0;  // added by guided matching
  double seconds = 0.0;            // wall time of the verification
  std::string reason;              // why it was rejected (empty when accepted)
};

class LoopVerifier {
 public:
  // The front-end supplies the descriptor distance, its thresholds and the window matcher; the
  // rig must be the query's. Both must outlive the verifier. Throws Error for an empty rig or
  // options out of range.
  LoopVerifier(const FeatureFrontend& frontend, const Rig& rig,
               const LoopVerifierOptions& options = LoopVerifierOptions());

  const LoopVerifierOptions& options() const { return options_; }

  // Loop closure: keyframe `query` of the map against keyframe `candidate` (its local map
  // excludes the query). Throws Error for unknown keyframes or a camera count unlike the rig's.
  LoopVerification verify_keyframe(const Map& map, KeyFrameId query, KeyFrameId candidate) const;

  // Loop closure in a map whose scale is not observable (monocular, visual-only): BoW matches
  // between the query keyframe's and the candidate keyframe's map points give a Sim(3) (RANSAC,
  // reprojection inliers in both keyframes, refinement), which places the query next to the
  // candidate and sets `scale`; then motion-only BA, guided matching of the candidate's local
  // map, BA and gamma as verify_keyframe. Throws as verify_keyframe.
  LoopVerification verify_keyframe_sim3(const Map& map, KeyFrameId query, KeyFrameId candidate) const;

  // Relocalization: a frame's per-camera features (one per rig camera; each camera with
  // features needs its vocabulary direct index, global.bow_features, e.g. from
  // transform_and_unify) against keyframe `candidate`.
  LoopVerification verify_frame(const Map& map, const std::vector<FeatureSet>& query_cameras,
                                KeyFrameId candidate) const;

 private:
  LoopVerification verify(const Map& map, const std::vector<const FeatureSet*>& query, KeyFrameId candidate,
                          KeyFrameId exclude) const;
  // From a first pose and its matches: motion-only BA, guided matching of the local map's
  // points, BA again; fills out's matches, inliers and pose. Returns the rejection reason
  // (empty when gamma is reached).
  std::string refine_and_extend(const Map& map, const std::vector<const FeatureSet*>& query,
                                const std::vector<KeyFrameId>& local, const SE3& T_w_b,
                                std::vector<PointMatch> current, LoopVerification* out) const;

  const FeatureFrontend& frontend_;
  const Rig& rig_;
  LoopVerifierOptions options_;
};

}  // namespace geoflow
