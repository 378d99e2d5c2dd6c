#include "sim/render_sequence.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "common/error.h"
#include "sim/dataset_writer.h"
#include "sim/exposure.h"
#include "sim/preview.h"
#include "sim/render.h"
#include "sim/sim_random.h"
#include "sim/texture.h"

namespace geoflow {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Process CPU time (all threads) in ms.
double cpu_ms() { return 1e3 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

constexpr const char* kMarker = "simulation.txt";

// What an earlier run may have left; only these are removed before writing again.
const char* const kOwnedEntries[] = {"mav0",         "rgb",           "depth",      "rgb.txt",
                                     "depth.txt",    "groundtruth.txt", "accelerometer.txt",
                                     "camchain.yaml", "groundtruth_body.tum", kMarker};

void prepare_output(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw Error("simulate: output " + dir.string() + " exists and is not a folder");
    const bool empty = fs::is_empty(dir, ec);
    if (!empty && !fs::exists(dir / kMarker, ec)) {
      throw Error("simulate: refusing to write into " + dir.string() +
                  ": the folder is not empty and holds no earlier simulation (" + kMarker + ")");
    }
    for (const char* entry : kOwnedEntries) {
      fs::remove_all(dir / entry, ec);
      if (ec) throw Error("simulate: cannot remove " + (dir / entry).string() + ": " + ec.message());
    }
  }
  fs::create_directories(dir, ec);
  if (ec) throw Error("simulate: cannot create " + dir.string() + ": " + ec.message());
}

std::string record(const SequenceSpec& spec, std::size_t frames, bool complete) {
  std::ostringstream s;
  s << "preset: " << spec.preset << "\n"
    << "seconds: " << spec.options.seconds << "\n"
    << "seed: " << spec.options.seed << "\n"
    << "camera_rate_hz: " << spec.camera_rate_hz << "\n"
    << "imu_rate_hz: " << spec.imu.rate_hz << "\n"
    << "session2: " << (spec.options.session2 ? "true" : "false") << "\n"
    << "image_scale: " << spec.options.image_scale << "\n"
    << "texels_per_metre: " << spec.options.texels_per_metre << "\n"
    << "textures: " << (spec.options.texture_folder.empty() ? "procedural" : spec.options.texture_folder) << "\n"
    << "line_delay_us: " << 1e6 * spec.exposure.line_delay_s << "\n"
    << "exposure_ms: " << 1e3 * spec.exposure.exposure_s << "\n"
    << "blur_samples: " << spec.exposure.blur_samples << "\n"
    << "depth_time_offset_ns: " << spec.depth_time_offset_ns << "\n"
    << "depth_drop_probability: " << spec.depth_drop_probability << "\n"
    << "cameras: " << spec.rig.size() << "\n"
    << "frames: " << frames << "\n"
    << "complete: " << (complete ? "true" : "false") << "\n";
  return s.str();
}

void write_record(const fs::path& dir, const std::string& text) {
  std::ofstream out(dir / kMarker);
  out << text;
  out.close();
  if (!out) throw Error("simulate: cannot write " + (dir / kMarker).string());
}

}  // namespace

cv::Mat render_sensor_depth(const SequenceSpec& spec, const RigRenderer& renderer, std::size_t k, int64_t t,
                            DepthKind kind, uint64_t noise_seed) {
  if (!spec.trajectory) throw Error("render_sensor_depth: the sequence has no trajectory");
  const int64_t t_depth = t + spec.depth_time_offset_ns;
  std::mt19937_64 drop_rng(derive_seed(noise_seed, 0xD0));
  const bool dropped = uniform01(drop_rng) < spec.depth_drop_probability;
  RowBandPoses pose;
  pose.rows_per_band = std::max(1, spec.rig.model(k).height());
  pose.T_w_b = {spec.trajectory->at(t_depth).T_w_b};
  const RenderedView view = renderer.render(k, pose, CameraLighting(), noise_seed, true, kind, 0.0);
  if (dropped) return cv::Mat::zeros(view.depth_m.size(), CV_32F);
  if (!spec.add_depth_noise) return view.depth_m;
  return apply_depth_noise(view.depth_m, view.incidence_cos, spec.depth_noise, derive_seed(noise_seed, 0xD),
                           view.image);
}

std::vector<GroundTruthState> ground_truth_states(const SimTrajectory& trajectory, const SimulatedImu& imu) {
  std::vector<GroundTruthState> states;
  states.reserve(imu.samples.size());
  for (std::size_t i = 0; i < imu.samples.size(); ++i) {
    const BodyState s = trajectory.at(imu.samples[i].t_ns);
    GroundTruthState g;
    g.t_ns = imu.samples[i].t_ns;
    g.T_w_b = s.T_w_b;
    g.v_w = s.v_w;
    g.b_g = imu.b_g.at(i);
    g.b_a = imu.b_a.at(i);
    states.push_back(g);
  }
  return states;
}

SequenceReport render_sequence(const SequenceSpec& spec, const std::string& out_dir,
                               const RenderSequenceOptions& options) {
  if (!spec.trajectory) throw Error("render_sequence: the sequence has no trajectory");
  if (spec.rig.size() == 0) throw Error("render_sequence: the rig has no camera");
  const auto t_start = Clock::now();
  std::unique_ptr<tbb::global_control> thread_limit;
  if (options.threads > 0) {
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                         static_cast<std::size_t>(options.threads));
  }
  std::error_code ec;
  if (!spec.textures.image_folder.empty() && !fs::is_directory(spec.textures.image_folder, ec)) {
    throw InputError(spec.textures.image_folder, "texture folder does not exist or is not a folder");
  }
  const fs::path dir(out_dir);
  prepare_output(dir);
  write_record(dir, record(spec, 0, false));

  SequenceReport report;
  report.out_dir = out_dir;
  report.cameras = spec.rig.size();

  auto t0 = Clock::now();
  const SceneTextures textures(spec.world, spec.textures);
  report.texture_seconds = ms_since(t0) * 1e-3;
  report.texels = textures.total_texels();

  RenderOptions render_options = spec.render;
  render_options.threads = options.threads;
  const RigRenderer renderer(spec.world, textures, spec.rig, render_options);

  const std::vector<int64_t> times = spec.frame_times_ns();
  if (times.empty()) throw Error("render_sequence: the sequence is too short for one frame");
  report.frames = times.size();
  report.first_ns = times.front();
  report.last_ns = times.back();

  EurocDatasetWriter euroc(out_dir, spec.rig, spec.camera_rate_hz, spec.depth_cameras);
  std::unique_ptr<TumRgbdDatasetWriter> tum;
  if (spec.write_tum_layout) {
    if (spec.depth_cameras.empty() || spec.depth_cameras.front() != 0) {
      throw Error("render_sequence: the TUM layout needs depth on camera 0");
    }
    tum = std::make_unique<TumRgbdDatasetWriter>(out_dir, spec.rig);
  }

  // Frames shown in the preview: evenly spaced, first and last included.
  std::vector<std::size_t> preview_at;
  const int preview_count = std::max(1, std::min<int>(options.preview_frames, static_cast<int>(times.size())));
  for (int i = 0; i < preview_count; ++i) {
    preview_at.push_back(preview_count == 1 ? 0 : (times.size() - 1) * static_cast<std::size_t>(i) / (preview_count - 1));
  }
  std::vector<ContactSheetRow> preview_rows(spec.rig.size() + spec.depth_cameras.size());
  std::vector<std::string> preview_labels;
  for (std::size_t k = 0; k < spec.rig.size(); ++k) preview_rows[k].label = spec.rig.camera(k).name;
  for (std::size_t j = 0; j < spec.depth_cameras.size(); ++j) {
    preview_rows[spec.rig.size() + j].label = "depth" + std::to_string(spec.depth_cameras[j]);
  }

  // The real-sensor path (sim/exposure.h, depth offset and drops); other sequences keep the
  // plain one, so their files stay bit-identical.
  check_exposure_timing(spec.exposure);
  const bool real_sensor = spec.exposure.active() || spec.depth_time_offset_ns != 0 || spec.depth_drop_probability > 0.0;
  double render_ms_total = 0.0, render_cpu_ms_total = 0.0, write_ms_total = 0.0;
  for (std::size_t f = 0; f < times.size(); ++f) {
    const int64_t t = times[f];
    const BodyState state = spec.trajectory->at(t);
    std::vector<cv::Mat> images(spec.rig.size()), depth(spec.rig.size());
    t0 = Clock::now();
    const double cpu0 = cpu_ms();
    for (std::size_t k = 0; k < spec.rig.size(); ++k) {
      const int cam = static_cast<int>(k);
      const bool want_depth = std::find(spec.depth_cameras.begin(), spec.depth_cameras.end(), cam) != spec.depth_cameras.end();
      const DepthKind kind = spec.rig.model(k).type_name() == "kannala-brandt" ? DepthKind::kRange : DepthKind::kZ;
      const uint64_t noise_seed = derive_seed(derive_seed(spec.seed, 0x5E5 + f), k);
      if (!real_sensor) {
        RenderedView view =
            renderer.render(k, state.T_w_b, spec.degradations.lighting(cam, t), noise_seed, want_depth, kind);
        spec.degradations.apply_occlusion(cam, t, &view.image);
        images[k] = view.image;
        if (want_depth) {
          depth[k] = spec.add_depth_noise ? apply_depth_noise(view.depth_m, view.incidence_cos, spec.depth_noise,
                                                              derive_seed(noise_seed, 0xD))
                                          : view.depth_m;
        }
        continue;
      }
      images[k] = render_exposed(renderer, k, *spec.trajectory, t, spec.degradations.lighting(cam, t), noise_seed,
                                 spec.exposure);
      spec.degradations.apply_occlusion(cam, t, &images[k]);
      if (want_depth) depth[k] = render_sensor_depth(spec, renderer, k, t, kind, noise_seed);
    }
    const double frame_ms = ms_since(t0);
    render_ms_total += frame_ms;
    render_cpu_ms_total += cpu_ms() - cpu0;

    t0 = Clock::now();
    euroc.add_frame(t, images, depth);
    if (tum) tum->add_frame_files(t, euroc.image_path(0, t), euroc.depth_path(0, t));
    write_ms_total += ms_since(t0);

    if (std::find(preview_at.begin(), preview_at.end(), f) != preview_at.end() && !options.preview_path.empty()) {
      char label[32];
      std::snprintf(label, sizeof(label), "t=%.2fs", 1e-9 * static_cast<double>(t - times.front()));
      preview_labels.push_back(label);
      for (std::size_t k = 0; k < spec.rig.size(); ++k) preview_rows[k].tiles.push_back(images[k]);
      for (std::size_t j = 0; j < spec.depth_cameras.size(); ++j) {
        preview_rows[spec.rig.size() + j].tiles.push_back(depth[static_cast<std::size_t>(spec.depth_cameras[j])]);
      }
    }
    if (options.progress) {
      SequenceProgress p;
      p.frame = f + 1;
      p.frames = times.size();
      p.render_ms = frame_ms;
      p.mean_render_ms_per_image = render_ms_total / static_cast<double>((f + 1) * spec.rig.size());
      p.mean_render_cpu_ms_per_image = render_cpu_ms_total / static_cast<double>((f + 1) * spec.rig.size());
      options.progress(p);
    }
  }

  ImuSimOptions imu_options = spec.imu;
  const SimulatedImu imu = simulate_imu(*spec.trajectory, spec.imu_noise, imu_options);
  const std::vector<GroundTruthState> gt = ground_truth_states(*spec.trajectory, imu);
  euroc.finish(imu.samples, spec.imu_noise, gt);
  if (tum) tum->finish(imu.samples, to_trajectory(gt), false);
  report.imu_samples = imu.samples.size();

  if (!options.preview_path.empty()) {
    write_preview_png(options.preview_path, make_contact_sheet(preview_rows, preview_labels));
  }
  report.render_ms_per_image = render_ms_total / static_cast<double>(times.size() * spec.rig.size());
  report.render_cpu_ms_per_image = render_cpu_ms_total / static_cast<double>(times.size() * spec.rig.size());
  report.write_ms_per_frame = write_ms_total / static_cast<double>(times.size());
  write_record(dir, record(spec, times.size(), true));
  report.total_seconds = ms_since(t_start) * 1e-3;
  return report;
}

}  // namespace geoflow
