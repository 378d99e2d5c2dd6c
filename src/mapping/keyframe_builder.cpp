#include "mapping/keyframe_builder.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/error.h"
#include "features/valid_mask.h"

namespace geoflow {

KeyFrameBuilder::KeyFrameBuilder(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                                 const KeyFrameBuilderOptions& options)
    : rig_(std::move(rig)), frontend_(frontend), options_(options) {
  if (!rig_) throw Error("KeyFrameBuilder: null rig");
  valid_masks_.resize(rig_->size());
}

const cv::Mat& KeyFrameBuilder::valid_mask(std::size_t camera) const {
  std::lock_guard<std::mutex> lock(masks_mutex_);
  cv::Mat& mask = valid_masks_.at(camera);
  if (mask.empty()) mask = make_valid_mask(rig_->model(camera), options_.valid_mask_border_px);
  return mask;
}

std::unique_ptr<KeyFrame> KeyFrameBuilder::build(const Frame& frame) const {
  if (frame.cameras.size() != rig_->size()) {
    throw Error("KeyFrameBuilder: the frame has " + std::to_string(frame.cameras.size()) +
                " cameras but the rig " + std::to_string(rig_->size()));
  }
  auto kf = std::make_unique<KeyFrame>();
  kf->t_ns = frame.t_ns;
  kf->T_w_b = frame.T_w_b;
  kf->v_w = frame.v_w;
  kf->bias = frame.bias;
  kf->imu_from_previous = frame.imu_from_keyframe;
  // Cameras in parallel where a core is free (the same result: each camera is independent).
  kf->cameras.resize(frame.cameras.size());
  std::vector<std::exception_ptr> errors(frame.cameras.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(frame.cameras.size())), [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c) {
      const std::size_t k = static_cast<std::size_t>(c);
      try {
        kf->cameras[k] = build_camera(frame.cameras[k], k);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return kf;
}

KeyFrameId KeyFrameBuilder::insert(const Frame& frame, Map* map) const {
  if (map == nullptr) throw Error("KeyFrameBuilder::insert: null map");
  return map->add_keyframe(build(frame));
}

KeyFrameCamera KeyFrameBuilder::build_camera(const FrameCamera& in, std::size_t camera) const {
  const std::size_t n = in.keypoints.size();
  auto check = [&](std::size_t size, const char* what) {
    if (size != n && size != 0) {
      throw Error(std::string("KeyFrameBuilder: camera ") + std::to_string(camera) + " has " +
                  std::to_string(n) + " keypoints but " + std::to_string(size) + " " + what);
    }
  };
  check(in.track_ids.size(), "track ids");
  check(in.point_ids.size(), "point ids");
  check(in.inlier.size(), "inlier flags");
  check(in.depth.size(), "depths");
  if (!in.descriptors.empty()) check(static_cast<std::size_t>(in.descriptors.rows), "descriptor rows");

  const CameraModel& model = rig_->model(camera);
  KeyFrameCamera out;
  FeatureSet& fs = out.features;
  fs.kind = frontend_ != nullptr ? frontend_->descriptor_kind() : DescriptorKind::kBinary256;
  fs.image_width = model.width();
  fs.image_height = model.height();
  fs.levels = options_.pyramid_levels;
  fs.scale_factor = options_.scale_factor;
  fs.keypoints = in.keypoints;
  out.track_ids = in.track_ids.empty() ? std::vector<int64_t>(n, -1) : in.track_ids;
  out.point_ids.assign(n, kNoMapPoint);
  for (std::size_t i = 0; i < in.point_ids.size(); ++i) {
    const bool inlier = in.inlier.empty() || in.inlier[i];
    if (inlier) out.point_ids[i] = in.point_ids[i];
  }
  out.depth = in.depth.empty() ? std::vector<float>(n, 0.0f) : in.depth;

  const bool has_image = !in.image.empty() && in.image.type() == CV_8UC1;
  const bool has_descriptors = in.descriptors.rows == static_cast<int>(n) && n > 0;
  if (has_descriptors) fs.descriptors = in.descriptors.clone();
  const bool to_describe = !has_descriptors && has_image && frontend_ != nullptr;
  const bool can_detect = options_.detect_new_features && has_image && frontend_ != nullptr;
  if (to_describe && !can_detect) frontend_->describe(in.image, &fs.keypoints, &fs.descriptors);

  if (can_detect) {
    cv::Mat mask;
    if (in.image.cols == model.width() && in.image.rows == model.height()) {
      mask = valid_mask(camera).clone();
    } else {
      mask = cv::Mat(in.image.size(), CV_8UC1, cv::Scalar(255));
    }
    for (const Keypoint& kp : fs.keypoints) {
      cv::circle(mask, cv::Point(static_cast<int>(std::lround(kp.uv.x())), static_cast<int>(std::lround(kp.uv.y()))),
                 options_.new_feature_min_distance_px, cv::Scalar(0), cv::FILLED);
    }
    FeatureSet fresh;
    if (to_describe) {
      // The tracked keypoints described on the pyramid the new ones are detected on.
      frontend_->extract_and_describe(in.image, mask, &fresh, &fs.keypoints, &fs.descriptors);
    } else {
      frontend_->extract(in.image, mask, &fresh);
    }
    fs.levels = fresh.levels;
    fs.scale_factor = fresh.scale_factor;
    if (!fresh.empty()) {
      fs.keypoints.insert(fs.keypoints.end(), fresh.keypoints.begin(), fresh.keypoints.end());
      if (fs.descriptors.empty()) {
        fs.descriptors = fresh.descriptors.clone();
      } else {
        cv::vconcat(fs.descriptors, fresh.descriptors, fs.descriptors);
      }
      const bool has_depth = !in.depth_image.empty() && in.depth_image.type() == CV_32F;
      for (const Keypoint& kp : fresh.keypoints) {
        out.track_ids.push_back(-1);
        out.point_ids.push_back(kNoMapPoint);
        out.depth.push_back(has_depth ? sample_valid_depth(in.depth_image, model, in.R_depth_image, kp.uv, options_.depth_validity) : 0.0f);
      }
    }
  }
  return out;
}

}  // namespace geoflow
