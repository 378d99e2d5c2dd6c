#include "system/run_relocalizer.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <mutex>

#include "common/error.h"
#include "features/valid_mask.h"
#include "loop/unified_descriptor.h"

namespace geoflow {

RelocalizerOptions run_relocalizer_options(const SystemConfig& config, const Vocabulary& vocabulary,
                                           bool deterministic, bool loop_closing) {
  RelocalizerOptions o = relocalizer_options_from_config(config, deterministic);
  // LoopCloser clamps kDefaultDirectIndexLevelsUp to levels - 2.
  if (loop_closing) {
    o.direct_index_levels_up = std::clamp(kDefaultDirectIndexLevelsUp, 1, std::max(1, vocabulary.levels() - 2));
  }
  return o;
}

int transfer_matches(const std::vector<PointMatch>& matches, const std::vector<FeatureSet>& extracted,
                     double max_px, Frame* frame) {
  int links = 0;
  for (FrameCamera& c : frame->cameras) c.point_ids.assign(c.size(), kNoMapPoint);
  for (const PointMatch& m : matches) {
    const std::size_t k = static_cast<std::size_t>(m.camera);
    if (k >= extracted.size() || k >= frame->cameras.size()) continue;
    const Eigen::Vector2f uv = extracted[k].keypoints[static_cast<std::size_t>(m.keypoint)].uv;
    FrameCamera& c = frame->cameras[k];
    double best = max_px * max_px;
    int nearest = -1;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const double d2 = (c.keypoints[i].uv - uv).squaredNorm();
      if (d2 <= best && c.point_ids[i] == kNoMapPoint) {
        best = d2;
        nearest = static_cast<int>(i);
      }
    }
    if (nearest < 0) continue;
    c.point_ids[static_cast<std::size_t>(nearest)] = m.point;
    ++links;
  }
  return links;
}

RunRelocalizer::RunRelocalizer(std::shared_ptr<const Vocabulary> vocabulary, const FeatureFrontend& frontend,
                               std::shared_ptr<const Rig> rig, const RelocalizerOptions& options, int border_px)
    : vocabulary_(std::move(vocabulary)), frontend_(frontend), rig_(std::move(rig)), options_(options) {
  if (!vocabulary_ || vocabulary_->empty()) throw Error("run relocalizer: empty vocabulary");
  if (!rig_) throw Error("run relocalizer: no rig");
  for (std::size_t k = 0; k < rig_->size(); ++k) masks_.push_back(make_valid_mask(rig_->model(k), border_px));
}

std::vector<FeatureSet> RunRelocalizer::extract(const Frame& frame) const {
  std::vector<FeatureSet> cameras(frame.cameras.size());
  for (std::size_t k = 0; k < frame.cameras.size() && k < masks_.size(); ++k) {
    const cv::Mat& image = frame.cameras[k].image;
    if (image.empty()) continue;
    frontend_.extract(image, masks_[k], &cameras[k]);
  }
  return cameras;
}

void RunRelocalizer::forget() {
  relocalizer_.reset();
  built_for_ = nullptr;
  built_keyframes_.clear();
  redescribed_.clear();
}

void RunRelocalizer::set_vocabulary(std::shared_ptr<const Vocabulary> vocabulary, int direct_index_levels_up) {
  if (!vocabulary || vocabulary->empty()) throw Error("run relocalizer: empty vocabulary");
  vocabulary_ = std::move(vocabulary);
  options_.direct_index_levels_up = direct_index_levels_up;
  forget();
  swapped_ = true;
}

RelocalizationAttempt RunRelocalizer::relocalize(Map* map, std::vector<FeatureSet>* cameras) {
  const auto t0 = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(map->update_mutex());
  const std::vector<KeyFrameId> ids = map->keyframe_ids();
  if (ids.empty()) {
    RelocalizationAttempt none;
    none.reason = "the map has no keyframes";
    return none;
  }
  const bool stale = swapped_ && std::find(redescribed_.begin(), redescribed_.end(), map) == redescribed_.end();
  if (stale) {
    // Descriptors of the vocabulary before the swap do not compare with the new one's.
    compute_place_descriptors(map, *vocabulary_, relocalizer_levels_up(options_, *vocabulary_));
    redescribed_.push_back(map);
  }
  if (stale || built_for_ != map || built_keyframes_ != ids || !relocalizer_) {
    const int levels_up = relocalizer_levels_up(options_, *vocabulary_);
    for (KeyFrameId id : ids) {
      KeyFrame* kf = map->keyframe(id);
      const bool described = !kf->unified_descriptor.empty() ||
                             std::any_of(kf->cameras.begin(), kf->cameras.end(),
                                         [](const KeyFrameCamera& c) { return !c.features.global.empty(); });
      if (!described) compute_keyframe_descriptors(*vocabulary_, kf, levels_up);
    }
    relocalizer_ = std::make_unique<Relocalizer>(*map, *rig_, frontend_, *vocabulary_, options_);
    built_for_ = map;
    built_keyframes_ = ids;
  }
  RelocalizationAttempt attempt = relocalizer_->relocalize(cameras);
  attempt.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return attempt;
}

}  // namespace geoflow
