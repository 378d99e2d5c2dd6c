#include "system/frontend_options.h"

namespace geoflow {

OrbOptions orb_options_from_config(const FeaturesConfig& f) {
  OrbOptions o;
  o.max_keypoints = f.max_keypoints_per_camera;
  o.levels = f.pyramid_levels;
  o.scale_factor = static_cast<float>(f.scale_factor);
  o.fast_threshold = f.fast_threshold;
  o.min_fast_threshold = f.min_fast_threshold;
  o.cell_size = f.grid_cell_px;
  return o;
}

}  // namespace geoflow
