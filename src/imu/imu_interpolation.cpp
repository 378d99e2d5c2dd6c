#include "imu/imu_interpolation.h"

#include <algorithm>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

void check_samples(const ImuSamples& samples) {
  if (samples.empty()) throw Error("IMU interpolation: no IMU samples");
  for (size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].t_ns <= samples[k - 1].t_ns) {
      throw Error("IMU interpolation: sample timestamps must increase strictly, but sample " +
                  std::to_string(k) + " has t=" + std::to_string(samples[k].t_ns) +
                  " ns after t=" + std::to_string(samples[k - 1].t_ns) + " ns");
    }
  }
}

// Index of the first sample with t >= t_ns (samples.size() if none).
size_t lower_index(const ImuSamples& samples, int64_t t_ns) {
  const auto it = std::lower_bound(samples.begin(), samples.end(), t_ns,
                                   [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
  return static_cast<size_t>(it - samples.begin());
}

// Interpolation on already checked samples.
ImuSample interpolate_checked(const ImuSamples& samples, int64_t t_ns,
                              int64_t max_extrapolation_ns) {
  const ImuSample& first = samples.front();
  const ImuSample& last = samples.back();
  ImuSample out;
  out.t_ns = t_ns;
  if (t_ns <= first.t_ns || t_ns >= last.t_ns) {
    const ImuSample& nearest = t_ns <= first.t_ns ? first : last;
    const int64_t gap = t_ns <= first.t_ns ? first.t_ns - t_ns : t_ns - last.t_ns;
    if (gap > max_extrapolation_ns) {
      throw Error("IMU interpolation: t=" + std::to_string(t_ns) +
                  " ns is outside the IMU samples [" + std::to_string(first.t_ns) + ", " +
                  std::to_string(last.t_ns) + "] ns by " + std::to_string(gap) +
                  " ns (more than the allowed " + std::to_string(max_extrapolation_ns) + " ns)");
    }
    out.gyro = nearest.gyro;
    out.accel = nearest.accel;
    return out;
  }
  const size_t hi = lower_index(samples, t_ns);
  const ImuSample& b = samples[hi];
  if (b.t_ns == t_ns) return b;
  const ImuSample& a = samples[hi - 1];
  const double w = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  out.gyro = (1.0 - w) * a.gyro + w * b.gyro;
  out.accel = (1.0 - w) * a.accel + w * b.accel;
  return out;
}

}  // namespace

ImuSample interpolate_imu(const ImuSamples& samples, int64_t t_ns, int64_t max_extrapolation_ns) {
  check_samples(samples);
  return interpolate_checked(samples, t_ns, max_extrapolation_ns);
}

ImuSamples imu_measurements_between(const ImuSamples& samples, int64_t t_start_ns,
                                    int64_t t_end_ns, int64_t max_extrapolation_ns) {
  if (t_end_ns <= t_start_ns) {
    throw Error("IMU interval: end time " + std::to_string(t_end_ns) +
                " ns must be after the start time " + std::to_string(t_start_ns) + " ns");
  }
  check_samples(samples);
  ImuSamples out;
  out.push_back(interpolate_checked(samples, t_start_ns, max_extrapolation_ns));
  for (size_t k = lower_index(samples, t_start_ns + 1);
       k < samples.size() && samples[k].t_ns < t_end_ns; ++k) {
    out.push_back(samples[k]);
  }
  out.push_back(interpolate_checked(samples, t_end_ns, max_extrapolation_ns));
  return out;
}

}  // namespace geoflow
