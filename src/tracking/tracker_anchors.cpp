// The tracker's anchor refinement: map-point tracks are aligned to the patch of the image where
// they were anchored (patch_alignment.h) right after the flow, so their error stays bounded.
#include <algorithm>
#include <cmath>

#include "features/patch_alignment.h"
#include "tracking/tracker.h"
#include "tracking/tracker_work.h"

namespace geoflow {
namespace {

// The anchor's pixel and the map point's projection there may differ by this much before the
// anchor is taken to be stale (a world-frame change, a re-linked track).
constexpr double kAnchorConsistencyPx = 4.0;

}  // namespace

void Tracker::refine_against_anchors(const TrackerFrameContext& ctx,
                                     std::vector<TrackerCameraWork>* work,
                                     TrackingResult* result) const {
  if (!options_.anchor_alignment || anchors_.size() != rig_.size()) return;
  PatchAlignmentOptions ao;
  ao.half_size = options_.anchor_half_size;
  ao.min_zncc = options_.anchor_min_zncc;
  const double s_max = options_.anchor_max_scale;
  for_each_camera([&](std::size_t k) {
    TrackerCameraWork& w = (*work)[k];
    const FrameCamera& pc = last_.cameras[k];
    const CameraModel& model = rig_.model(k);
    const SE3 T_c_w = (ctx.pred.T_w_b * rig_.T_b_c(k)).inverse();
    const cv::Mat& image = trackers_[k].current_image();
    CameraTrackingStats& stats = result->cameras[k];
    for (std::size_t i = 0; i < pc.size(); ++i) {
      if (!w.ok[i] || !w.guided[i]) continue;
      const auto a = anchors_[k].find(pc.track_ids[i]);
      const LocalMapPoint* p = ctx.local.find(pc.point_ids[i]);
      bool aligned = false, keep_anchor = false;
      if (a != anchors_[k].end() && a->second.pose_known && p != nullptr) {
        const TrackAnchor& anchor = a->second;
        const Eigen::Vector3d P_a = anchor.T_w_c.inverse() * p->P_w;
        Eigen::Vector2d uv_a_map, uv_pred;
        Eigen::Matrix2d A;
        if (model.project(P_a, &uv_a_map) &&
            (uv_a_map - anchor.uv.cast<double>()).norm() <= kAnchorConsistencyPx &&
            predict_patch_warp(model, model, anchor.uv.cast<double>(), P_a.norm(),
                               T_c_w * anchor.T_w_c, &A, &uv_pred) &&
            warp_within_range(A, ao.min_warp_scale, ao.max_warp_scale)) {
          Eigen::Vector2d uv = w.flowed_uv[i].cast<double>();
          if (align_warped_patch(anchor.image, anchor.uv.cast<double>(), A, image, ao, &uv) ==
                  PatchAlignment::kAligned &&
              trackers_[k].is_valid(uv.cast<float>())) {
            w.flowed_uv[i] = uv.cast<float>();
            aligned = true;
            keep_anchor = warp_within_range(A, 1.0 / s_max, s_max);
          }
        }
      }
      if (aligned) ++stats.anchor_aligned;
      if (!keep_anchor) {
        w.reanchor.push_back(pc.track_ids[i]);
        if (a != anchors_[k].end() && a->second.pose_known) ++stats.anchor_reset;
      }
    }
    std::sort(w.reanchor.begin(), w.reanchor.end());
  });
}

void Tracker::update_anchors(const Frame& frame, bool pose_known,
                             const std::vector<TrackerCameraWork>& work) {
  if (!options_.anchor_alignment) return;
  anchors_.resize(rig_.size());
  for (std::size_t k = 0; k < rig_.size() && k < frame.cameras.size(); ++k) {
    const FrameCamera& c = frame.cameras[k];
    const std::vector<int64_t>& reanchor = work[k].reanchor;
    std::unordered_map<int64_t, TrackAnchor> next;
    next.reserve(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      const int64_t id = c.track_ids[i];
      const auto old = anchors_[k].find(id);
      if (old != anchors_[k].end() && !std::binary_search(reanchor.begin(), reanchor.end(), id)) {
        next.emplace(id, old->second);
        continue;
      }
      TrackAnchor a;
      a.image = c.image;
      a.uv = c.keypoints[i].uv;
      a.T_w_c = frame.T_w_b * rig_.T_b_c(k);
      a.pose_known = pose_known;
      next.emplace(id, a);
    }
    anchors_[k] = std::move(next);
  }
}

void Tracker::forget_anchor_poses() {
  for (auto& camera : anchors_) {
    for (auto& [id, anchor] : camera) anchor.pose_known = false;
  }
}

}  // namespace geoflow
