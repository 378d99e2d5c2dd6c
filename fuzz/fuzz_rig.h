// Fuzz-target helper: the one-camera rig the map target loads against and its seed maps are
// saved with (EuRoC cam0's intrinsics), so seeds pass the fingerprint check.
#pragma once

#include "camera/camera_factory.h"
#include "camera/rig.h"

namespace geoflow::fuzz {

inline Rig fuzz_rig() {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215, 248.375}, {}),
                  SE3()});
  return rig;
}

}  // namespace geoflow::fuzz
