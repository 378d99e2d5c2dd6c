// Local visual-inertial bundle adjustment over a keyframe window and global BA over the whole
// problem: multi-camera reprojection, IMU and GICP factors, Schur solver, outlier rejection.
#pragma once

#include <vector>

#include "backend/ba_types.h"

namespace geoflow {

// Optimises the keyframes listed in `window` (their `fixed` flag still holds) and every
// non-fixed point they observe. Keyframes outside the window that observe those points enter
// the problem held fixed (older covisible keyframes); so does a keyframe outside the window
// joined to a window keyframe by an IMU or relative-pose edge (ORB-SLAM3 keeps the keyframe
// before the window fixed with its IMU edge). When nothing in the problem is fixed, the oldest
// window keyframe's pose is fixed for the gauge. Writes the optimised states and points back
// into *problem (and re-integrated pre-integrations into its IMU edges). Throws
// geoflow::Error on invalid input (no rig, indices out of range, rounds < 1).
BaReport local_bundle_adjustment(BaProblem* problem, const std::vector<int>& window,
                                 const BaOptions& options = BaOptions());

// The window is the last `window_size` keyframes by index (time order).
BaReport local_bundle_adjustment(BaProblem* problem, int window_size = 10,
                                 const BaOptions& options = BaOptions());

// Every keyframe and point; fixed flags hold; if nothing is fixed, the first keyframe's pose
// is fixed for the gauge.
BaReport global_bundle_adjustment(BaProblem* problem, const BaOptions& options = BaOptions());

}  // namespace geoflow
