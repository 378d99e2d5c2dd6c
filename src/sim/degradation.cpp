#include "sim/degradation.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {

CameraLighting DegradationSchedule::lighting(int camera, int64_t t_ns) const {
  CameraLighting out = base_lighting;
  if (const CameraOutage* o = outage(camera, t_ns); o != nullptr && o->kind == OutageKind::kBlack) {
    out.black = true;
    return out;
  }
  if (drift_amplitude != 0.0 && drift_period_s > 0.0) {
    // Phase from the time modulo the period in integer ns: exact even at epoch-like times.
    const int64_t period_ns = static_cast<int64_t>(std::llround(drift_period_s * 1e9));
    const int64_t in_period = ((t_ns % period_ns) + period_ns) % period_ns;
    std::mt19937_64 rng(derive_seed(seed, static_cast<uint64_t>(camera)));
    const double phase = uniform(rng, 0.0, 2.0 * M_PI);
    out.gain *= 1.0 + drift_amplitude * std::sin(2.0 * M_PI * static_cast<double>(in_period) / period_ns + phase);
  }
  for (const IlluminationChange& c : illumination_changes) {
    if (c.camera >= 0 && c.camera != camera) continue;
    if (t_ns < c.start_ns || t_ns >= c.until_ns) continue;
    double ramp = 1.0;
    if (c.ramp_end_ns > c.start_ns && t_ns < c.ramp_end_ns) {
      ramp = static_cast<double>(t_ns - c.start_ns) / static_cast<double>(c.ramp_end_ns - c.start_ns);
    }
    out.gain *= 1.0 + (c.gain - 1.0) * ramp;
    out.offset += c.offset * ramp;
    out.gamma *= 1.0 + (c.gamma - 1.0) * ramp;
  }
  return out;
}

const CameraOutage* DegradationSchedule::outage(int camera, int64_t t_ns) const {
  for (const CameraOutage& o : outages) {
    if (o.camera == camera && t_ns >= o.start_ns && t_ns < o.end_ns) return &o;
  }
  return nullptr;
}

void DegradationSchedule::apply_occlusion(int camera, int64_t t_ns, cv::Mat* image) const {
  const CameraOutage* o = outage(camera, t_ns);
  if (o == nullptr || o->kind != OutageKind::kOccluded) return;
  // The same blob for the whole interval: an object held in front of the lens.
  occlude_image(image, 0.55, derive_seed(seed, 1000 + static_cast<uint64_t>(camera)));
}

void add_auto_exposure_steps(DegradationSchedule* schedule, int64_t start_ns, int64_t end_ns, double period_s,
                             double max_step, uint64_t seed) {
  if (schedule == nullptr) throw Error("add_auto_exposure_steps: null schedule");
  if (!(period_s > 0.0) || !(max_step > 0.0) || !(max_step < 1.0)) {
    throw Error("add_auto_exposure_steps: needs period_s > 0 and max_step in (0, 1)");
  }
  const int64_t period_ns = static_cast<int64_t>(std::llround(period_s * 1e9));
  std::mt19937_64 rng(seed);
  double level = 1.0;
  for (int64_t t = start_ns + period_ns; t < end_ns; t += period_ns) {
    const double factor = 1.0 + uniform(rng, 0.5, 1.0) * max_step;
    level = level < 1.0 ? level * factor : level / factor;
    IlluminationChange step;
    step.camera = -1;
    step.start_ns = step.ramp_end_ns = t;
    step.until_ns = t + period_ns;
    step.gain = level;
    schedule->illumination_changes.push_back(step);
  }
}

void occlude_image(cv::Mat* image, double coverage, uint64_t seed) {
  if (image == nullptr || image->empty() || image->type() != CV_8UC1) {
    throw Error("occlude_image: needs a non-empty CV_8UC1 image");
  }
  coverage = std::clamp(coverage, 0.0, 1.0);
  std::mt19937_64 rng(seed);
  const int w = image->cols, h = image->rows;
  // A half ellipse on one image side, reaching `coverage` of the way across: its area
  // (pi / 2) * coverage * 0.75 (minus what leaves the image) is about `coverage` of the image.
  const int side = static_cast<int>(uniform_index(rng, 4));
  const double along = uniform(rng, 0.3, 0.7);
  cv::Point2d centre;
  cv::Size axes;
  if (side < 2) {  // left or right
    centre = cv::Point2d(side == 0 ? 0.0 : w - 1.0, along * h);
    axes = cv::Size(static_cast<int>(coverage * w), static_cast<int>(0.75 * h));
  } else {  // top or bottom
    centre = cv::Point2d(along * w, side == 2 ? 0.0 : h - 1.0);
    axes = cv::Size(static_cast<int>(0.75 * w), static_cast<int>(coverage * h));
  }
  cv::Mat mask = cv::Mat::zeros(h, w, CV_32F);
  cv::ellipse(mask, cv::Point(static_cast<int>(centre.x), static_cast<int>(centre.y)), axes,
              uniform(rng, -20.0, 20.0), 0, 360, cv::Scalar(1.0), cv::FILLED);
  const int blur = (std::max(3, std::min(w, h) / 12)) | 1;  // out of focus: soft edge
  cv::GaussianBlur(mask, mask, cv::Size(blur, blur), 0);
  const double dark = uniform(rng, 8.0, 30.0);
  for (int v = 0; v < h; ++v) {
    uint8_t* px = image->ptr<uint8_t>(v);
    const float* m = mask.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      if (px[u] == 0) continue;  // keeps the black outside of a fisheye image circle black
      px[u] = static_cast<uint8_t>(std::lround((1.0 - m[u]) * px[u] + m[u] * dark));
    }
  }
}

int make_walls_low_texture(World* world) {
  if (world == nullptr) throw Error("make_walls_low_texture: null world");
  std::vector<int> walls = quads_of_kind(*world, QuadKind::kWall);
  int changed = 0;
  for (int i : walls) changed += world->quads[static_cast<std::size_t>(i)].low_texture ? 0 : 1;
  mark_low_texture(world, walls);
  return changed;
}

}  // namespace geoflow
