#include "imu/stationary_detection.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace {

// Statistics of samples [begin, end).
StationaryEstimate evaluate(const ImuSamples& s, size_t begin, size_t end,
                            const StationaryDetectionOptions& o) {
  StationaryEstimate e;
  e.num_samples = static_cast<int>(end - begin);
  if (e.num_samples < 2) {
    e.reason = "fewer than 2 IMU samples";
    return e;
  }
  e.t_start_ns = s[begin].t_ns;
  e.t_end_ns = s[end - 1].t_ns;
  const double n = e.num_samples;
  Eigen::Vector3d gyro_mean = Eigen::Vector3d::Zero(), accel_mean = Eigen::Vector3d::Zero();
  double norm_mean = 0.0;
  for (size_t k = begin; k < end; ++k) {
    gyro_mean += s[k].gyro;
    accel_mean += s[k].accel;
    norm_mean += s[k].accel.norm();
  }
  gyro_mean /= n;
  accel_mean /= n;
  norm_mean /= n;
  Eigen::Vector3d gyro_var = Eigen::Vector3d::Zero();
  double norm_var = 0.0;
  for (size_t k = begin; k < end; ++k) {
    gyro_var += (s[k].gyro - gyro_mean).cwiseAbs2();
    norm_var += std::pow(s[k].accel.norm() - norm_mean, 2);
  }
  e.gyro_std = (gyro_var / (n - 1.0)).cwiseSqrt().norm();
  e.accel_norm_std = std::sqrt(norm_var / (n - 1.0));
  e.accel_norm_mean = norm_mean;
  e.gyro_bias = gyro_mean;

  const double duration = 1e-9 * static_cast<double>(e.t_end_ns - e.t_start_ns);
  auto fmt = [](double v) { return std::to_string(v); };
  if (duration + 1e-9 < o.min_duration_s) {
    e.reason = "window of " + fmt(duration) + " s is shorter than " + fmt(o.min_duration_s) + " s";
  } else if (e.accel_norm_std > o.max_accel_norm_std) {
    e.reason = "accelerometer norm std " + fmt(e.accel_norm_std) + " m/s^2 above " +
               fmt(o.max_accel_norm_std);
  } else if (e.gyro_std > o.max_gyro_std) {
    e.reason = "gyroscope std " + fmt(e.gyro_std) + " rad/s above " + fmt(o.max_gyro_std);
  } else if (gyro_mean.norm() > o.max_gyro_mean) {
    e.reason = "mean gyroscope rate " + fmt(gyro_mean.norm()) + " rad/s above " +
               fmt(o.max_gyro_mean);
  } else if (std::abs(accel_mean.norm() - o.gravity_magnitude) > o.max_gravity_error) {
    e.reason = "mean specific force " + fmt(accel_mean.norm()) + " m/s^2 is not gravity (" +
               fmt(o.gravity_magnitude) + ")";
  } else {
    e.stationary = true;
  }
  // At rest the accelerometer measures -gravity in the body frame.
  const Eigen::Vector3d up_b = accel_mean.normalized();
  e.gravity_b = -up_b;
  e.pitch = std::atan2(-up_b.x(), std::hypot(up_b.y(), up_b.z()));
  e.roll = std::atan2(up_b.y(), up_b.z());
  e.R_w_b = (Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX()))
                .toRotationMatrix();
  return e;
}

void check_options(const StationaryDetectionOptions& o) {
  if (!(o.min_duration_s > 0.0) || !(o.extension_step_s > 0.0)) {
    throw Error("stationary detection: min_duration_s and extension_step_s must be > 0");
  }
}

// First index >= from with t >= t_ns (samples are in time order).
size_t index_at(const ImuSamples& s, size_t from, int64_t t_ns) {
  const auto it = std::lower_bound(s.begin() + static_cast<std::ptrdiff_t>(from), s.end(), t_ns,
                                   [](const ImuSample& a, int64_t t) { return a.t_ns < t; });
  return static_cast<size_t>(it - s.begin());
}

}  // namespace

StationaryEstimate check_stationary(const ImuSamples& window,
                                    const StationaryDetectionOptions& options) {
  check_options(options);
  return evaluate(window, 0, window.size(), options);
}

StationaryEstimate detect_stationary_start(const ImuSamples& samples,
                                           const StationaryDetectionOptions& options) {
  check_options(options);
  for (size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].t_ns <= samples[k - 1].t_ns) {
      throw Error("stationary detection: IMU sample timestamps must increase strictly (sample " +
                  std::to_string(k) + ")");
    }
  }
  if (samples.size() < 2) return evaluate(samples, 0, samples.size(), options);
  const int64_t t0 = samples.front().t_ns;
  const int64_t min_ns = static_cast<int64_t>(std::llround(options.min_duration_s * 1e9));
  const int64_t step_ns = static_cast<int64_t>(std::llround(options.extension_step_s * 1e9));
  // Inclusive end at t0 + min duration.
  size_t end = index_at(samples, 0, t0 + min_ns) + 1;
  if (end > samples.size()) {
    StationaryEstimate e = evaluate(samples, 0, samples.size(), options);
    e.stationary = false;
    if (e.reason.empty()) e.reason = "IMU window is shorter than the minimum rest duration";
    return e;
  }
  StationaryEstimate first = evaluate(samples, 0, end, options);
  if (!first.stationary) return first;
  for (;;) {
    const int64_t t_next = samples[end - 1].t_ns + step_ns;
    const size_t next_end = std::min(samples.size(), index_at(samples, end, t_next) + 1);
    if (next_end == end) break;  // no more samples
    const size_t trailing_begin = index_at(samples, 0, samples[next_end - 1].t_ns - min_ns);
    if (!evaluate(samples, trailing_begin, next_end, options).stationary) break;
    end = next_end;
  }
  StationaryEstimate whole = evaluate(samples, 0, end, options);
  // Slow drifts can push the statistics of the whole period over a threshold that every
  // trailing window met; the first window is then the rest period.
  return whole.stationary ? whole : first;
}

}  // namespace geoflow
