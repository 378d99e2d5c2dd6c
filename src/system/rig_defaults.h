// Defaults derived from the calibration: pixel-sized options (pyramid levels, keypoint budget,
// flow window, search radius, keyframe parallax) scaled to the rig's image size and focal length.
#pragma once

#include <string>
#include <vector>

#include "camera/rig.h"
#include "io/config.h"

namespace geoflow {

// The reference the built-in defaults were chosen for: EuRoC's 752x480 pinhole, f ~ 460 px.
constexpr double kReferenceFocalPx = 460.0;
constexpr double kReferenceImageArea = 752.0 * 480.0;

// Mean focal length in pixels of the rig's cameras: fx, fy for both models (the first two
// intrinsics); Kannala-Brandt's f is the same angular resolution at the centre.
double mean_focal_px(const Rig& rig);

// `config` with each option the config file did not set (config.keys_from_file) replaced by a
// value scaled to the rig. `notes` (optional) receives "section.key: old -> new (why)" for each
// change. Options the file set are kept as they are.
SystemConfig adapt_config_to_rig(const SystemConfig& config, const Rig& rig, std::vector<std::string>* notes = nullptr);

}  // namespace geoflow
