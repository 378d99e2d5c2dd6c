// Timestamp matching between sensor streams: N camera streams grouped into multi-frames within a
// tolerance (unmatched frames are reported, never paired), and one-to-one nearest association.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace geoflow {

struct StreamSyncResult {
  // groups[g][k] = index into timestamps[k] of camera k's frame in multi-frame g.
  std::vector<std::vector<std::size_t>> groups;
  // (camera, index) of every frame that has no partner in some other camera.
  std::vector<std::pair<std::size_t, std::size_t>> unmatched;
};

// Greedy sweep over strictly increasing per-camera timestamps: the frames at the heads of all
// streams form a multi-frame when max - min <= tolerance_ns; otherwise the earliest head cannot
// match any remaining frame of the stream that is too far ahead, so it is reported and skipped.
StreamSyncResult synchronize_streams(const std::vector<std::vector<int64_t>>& timestamps,
                                     int64_t tolerance_ns);

// One-to-one association of sorted `a` to sorted `b`: pairs closer than tolerance_ns are taken in
// order of increasing |a - b| (TUM's associate.py rule). Result[i] = index into b, or -1.
std::vector<long> associate_nearest(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                    int64_t tolerance_ns);

}  // namespace geoflow
