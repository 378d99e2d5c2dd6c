// IMU measurements over a time interval [t_start, t_end], with linearly interpolated end points.
// Pre-integration and propagation share it, so consecutive intervals tile the time axis exactly.
#pragma once

#include <cstdint>

#include "imu/imu_types.h"

namespace geoflow {

// How far (ns) a requested time may lie outside the samples before it is an error; inside that
// margin the nearest sample is held (IMU messages often arrive a little after the frame).
constexpr int64_t kDefaultMaxImuExtrapolationNs = 20'000'000;

// The measurement at t_ns: linear interpolation between the two samples around it, or the
// nearest sample when t_ns is outside the samples by at most max_extrapolation_ns.
// Throws geoflow::Error for no samples, timestamps that do not increase strictly, or a time
// further than max_extrapolation_ns outside the samples.
ImuSample interpolate_imu(const ImuSamples& samples, int64_t t_ns,
                          int64_t max_extrapolation_ns = kDefaultMaxImuExtrapolationNs);

// The measurement points of [t_start_ns, t_end_ns]: the interpolated measurement at t_start_ns,
// every sample strictly inside the interval, and the interpolated measurement at t_end_ns.
// Requires t_end_ns > t_start_ns (throws geoflow::Error otherwise). Midpoint integration of the
// returned points over consecutive intervals uses the same boundary values on both sides.
ImuSamples imu_measurements_between(const ImuSamples& samples, int64_t t_start_ns,
                                    int64_t t_end_ns,
                                    int64_t max_extrapolation_ns = kDefaultMaxImuExtrapolationNs);

}  // namespace geoflow
