// A stable 64-bit fingerprint of a rig's calibration (cameras, models, image sizes, intrinsics,
// distortion, extrinsics), stored in map files so a map is only reused with the rig it was built on.
#pragma once

#include <cstddef>
#include <cstdint>

#include "camera/rig.h"

namespace geoflow {

// FNV-1a 64 over a canonical byte string: the number of cameras, then per camera its model type
// name, image width and height, intrinsics, distortion coefficients, and T_b_c as the rotation
// matrix and translation. Real values are quantised to 1e-9 (llround(v * 1e9)) so a calibration
// written out and read back with ~15 significant digits keeps its fingerprint. Camera names and
// the model's field-of-view limit are not part of it. The same on every build and platform
// (unlike std::hash).
uint64_t rig_fingerprint(const Rig& rig);

// FNV-1a 64 of a byte string, continuing from `hash` (the offset basis by default).
uint64_t fnv1a64(const void* data, std::size_t size, uint64_t hash = 0xcbf29ce484222325ull);

}  // namespace geoflow
