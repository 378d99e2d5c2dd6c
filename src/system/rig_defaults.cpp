#include "system/rig_defaults.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"

namespace geoflow {
namespace {

bool set_by_file(const SystemConfig& config, const std::string& key) {
  return std::find(config.keys_from_file.begin(), config.keys_from_file.end(), key) != config.keys_from_file.end();
}

template <typename T>
void adapt(const SystemConfig& original, const std::string& key, T* value, T derived, const std::string& why,
           std::vector<std::string>* notes) {
  if (set_by_file(original, key) || *value == derived) return;
  if (notes) {
    std::ostringstream s;
    s << key << ": " << *value << " -> " << derived << " (" << why << ")";
    notes->push_back(s.str());
  }
  *value = derived;
}

}  // namespace

double mean_focal_px(const Rig& rig) {
  if (rig.size() == 0) throw Error("mean_focal_px: the rig has no cameras");
  double sum = 0.0;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    const std::vector<double> in = rig.model(k).intrinsics();
    if (in.size() < 2) throw Error("mean_focal_px: camera " + rig.camera(k).name + " has no focal length");
    sum += 0.5 * (in[0] + in[1]);
  }
  return sum / static_cast<double>(rig.size());
}

SystemConfig adapt_config_to_rig(const SystemConfig& config, const Rig& rig, std::vector<std::string>* notes) {
  SystemConfig out = config;
  const double focal = mean_focal_px(rig);
  int min_side = rig.model(0).width();
  double area = 0.0;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    min_side = std::min({min_side, rig.model(k).width(), rig.model(k).height()});
    area += static_cast<double>(rig.model(k).width()) * rig.model(k).height();
  }
  area /= static_cast<double>(rig.size());
  const double linear = std::sqrt(area / kReferenceImageArea);  // image size relative to EuRoC's
  const double focal_ratio = focal / kReferenceFocalPx;
  std::ostringstream size_text;
  size_text << "images " << static_cast<int>(std::lround(std::sqrt(area))) << " px square-equivalent";
  std::ostringstream focal_text;
  focal_text << "focal " << std::lround(focal) << " px";

  // Pyramid: the coarsest level keeps at least ~80 px on the short side (ORB-SLAM's 8 levels
  // at 480 rows), never fewer than 3 levels.
  const double scale = config.features.scale_factor;
  const int levels = std::clamp(
      static_cast<int>(std::floor(std::log(std::max(1.0, min_side / 80.0)) / std::log(scale))) + 1, 3, 8);
  adapt(config, "features.pyramid_levels", &out.features.pyramid_levels, levels, size_text.str(), notes);

  // Keypoint budget: the paper's 500 for EuRoC-sized images, fewer for small ones (keypoint
  // density stays bounded), at least 200.
  const int budget = std::clamp(static_cast<int>(std::lround(500.0 * linear / 10.0) * 10), 200, 500);
  adapt(config, "features.max_keypoints_per_camera", &out.features.max_keypoints_per_camera, budget,
        size_text.str(), notes);

  // Flow window: 21 px at EuRoC's focal length, scaled with the focal length (the window's angle),
  // odd, in [5, 21]. Why the angle: translation-only Lucas-Kanade drifts along a track where the
  // patch changes scale (a wall sweeping past a side camera), by about the scale change times the
  // offset of the window's gradient centroid, and that bias accumulates frame after frame. On
  // corridor-loop-rig3 at half resolution (focal 95 px), measured against the physical points:
  // the side cameras' mean track error was -0.33 / +0.58 px with 11 px (the size rule), -0.03 /
  // 0.00 px with 5 px; global VI-BA started at ground truth then moved 0.30 m vs 0.08 m away.
  int window = std::clamp(static_cast<int>(std::lround(21.0 * focal_ratio)), 5, 21);
  if (window % 2 == 0) ++window;
  adapt(config, "tracking.klt_window", &out.tracking.klt_window, window, focal_text.str(), notes);

  // Pixel thresholds that stand for angles: scaled by focal length, with floors that keep the
  // search windows wider than the flow noise.
  const double radius = std::max(8.0, std::round(15.0 * focal_ratio));
  adapt(config, "tracking.search_radius_px", &out.tracking.search_radius_px, radius, focal_text.str(), notes);
  const double parallax = std::max(3.0, std::round(10.0 * focal_ratio * 2.0) / 2.0);
  adapt(config, "mapping.keyframe_parallax_px", &out.mapping.keyframe_parallax_px, parallax, focal_text.str(), notes);
  return out;
}

}  // namespace geoflow
