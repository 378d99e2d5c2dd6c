// The representative descriptor of a map point: among its observations' descriptors, the one
// with the least median distance to all of them (ORB-SLAM's distinctive descriptor).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "features/feature_types.h"

namespace geoflow {

// Index into `rows` (each `row_bytes` long: 32-byte binary rows, or float rows for kFloat) of
// the descriptor whose median distance to every row, itself included, is least; the first such
// index on ties; 0 for an empty list. The median is the element (n - 1) / 2 of the n sorted
// distances. Binary distances are counted in integers (they are integers), so the choice is the
// one exact double arithmetic makes, at a fraction of its cost: a point seen by hundreds of
// keyframes (a room revisited for minutes) is updated on every observation added or removed.
std::size_t least_median_distance_index(DescriptorKind kind, const std::vector<const uint8_t*>& rows, int row_bytes);

}  // namespace geoflow
