// The ORB front-end's options from the system configuration's features section, shared by
// geoflow run (System) and geoflow localize so both extract the same features.
#pragma once

#include "features/orb/orb_frontend.h"
#include "io/config.h"

namespace geoflow {

OrbOptions orb_options_from_config(const FeaturesConfig& features);

}  // namespace geoflow
