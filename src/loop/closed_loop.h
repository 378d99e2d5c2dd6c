// One accepted loop as loop closing and the run's statistics report it: the two keyframes by
// time (ids change when maps merge, times do not), the inliers, the correction, the relative pose.
#pragma once

#include <cstdint>

#include "geometry/se3.h"

namespace geoflow {

struct ClosedLoop {
  int64_t query_t_ns = 0;      // the query keyframe's time
  int64_t candidate_t_ns = 0;  // the old keyframe's time
  int inliers = 0;             // of the verification, over all cameras
  double correction_m = 0.0;   // how far the correction moved the query
  SE3 T_candidate_query;       // the verified relative pose of the two keyframes' bodies
};

}  // namespace geoflow
