// `geoflow simulate`: renders a named synthetic sequence (multi-camera images, depth, IMU, ground
// truth, calibration) into EuRoC (and TUM RGB-D) folders, with progress and render timings.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "app/commands.h"
#include "common/error.h"
#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"

namespace geoflow::app {
namespace {

struct SimulateArguments {
  std::string preset;
  std::string out_dir;
  double seconds = 0.0;
  uint64_t seed = 1;
  double rate_hz = 0.0;  // used when rate_given; otherwise the preset's rate
  bool rate_given = false;
  double imu_rate_hz = 200.0;
  bool session2 = false;
  std::string textures;
  std::string preview;
  int preview_frames = 4;
  int threads = 0;
  double image_scale = 1.0;
  double texels_per_metre = 400.0;
  bool no_depth_noise = false;
  bool list = false;
};

void list_presets() {
  std::printf("presets (geoflow simulate --preset NAME --out DIR):\n");
  for (const std::string& name : sequence_preset_names()) {
    std::printf("  %-28s %s\n", name.c_str(), sequence_preset_description(name).c_str());
  }
  std::printf("  --session2 on any preset: same world, another trajectory and lighting, 1 h later\n");
}

void run_simulate(const SimulateArguments& args) {
  if (args.list) {
    list_presets();
    return;
  }
  if (args.preset.empty()) throw Error("simulate: --preset is required (see --list)");
  if (args.out_dir.empty()) throw Error("simulate: --out is required");
  if (args.seconds < 0.0 || args.seconds > 3600.0) throw Error("simulate: --seconds must be in [0, 3600]");
  if (args.rate_given && (!(args.rate_hz > 0.0) || args.rate_hz > 1000.0)) {
    throw Error("simulate: --rate must be in (0, 1000] Hz");
  }
  if (args.threads < 0) throw Error("simulate: --threads must be >= 0");
  if (args.preview_frames < 1 || args.preview_frames > 50) throw Error("simulate: --preview-frames must be in [1, 50]");

  SequenceOptions options;
  options.seconds = args.seconds;
  options.seed = args.seed;
  options.camera_rate_hz = args.rate_given ? args.rate_hz : 0.0;  // 0: the preset's
  options.imu_rate_hz = args.imu_rate_hz;
  options.session2 = args.session2;
  options.texture_folder = args.textures;
  options.image_scale = args.image_scale;
  options.texels_per_metre = args.texels_per_metre;
  SequenceSpec spec = make_sequence_preset(args.preset, options);
  if (args.no_depth_noise) spec.add_depth_noise = false;

  std::printf("simulate: %s%s - %s\n", spec.preset.c_str(), args.session2 ? " (session 2)" : "", spec.description.c_str());
  std::printf("simulate: %zu camera(s), %.2f s at %.1f Hz, IMU %.0f Hz, seed %llu -> %s\n", spec.rig.size(),
              spec.options.seconds, spec.camera_rate_hz, spec.imu.rate_hz,
              static_cast<unsigned long long>(spec.seed), args.out_dir.c_str());
  std::fflush(stdout);

  RenderSequenceOptions render_options;
  render_options.threads = args.threads;
  render_options.preview_path = args.preview;
  render_options.preview_frames = args.preview_frames;
  render_options.progress = [](const SequenceProgress& p) {
    // About 20 progress lines per sequence, plus the first and last frame.
    const std::size_t step = std::max<std::size_t>(1, p.frames / 20);
    if (p.frame == 1 || p.frame == p.frames || p.frame % step == 0) {
      std::printf("frame %zu/%zu: render %.1f ms; per camera image on average %.1f ms wall, %.1f ms CPU\n", p.frame,
                  p.frames, p.render_ms, p.mean_render_ms_per_image, p.mean_render_cpu_ms_per_image);
      std::fflush(stdout);
    }
  };
  const SequenceReport report = render_sequence(spec, args.out_dir, render_options);
  std::printf("simulate: textures %.2f s (%.1f M texels with mip levels)\n", report.texture_seconds,
              static_cast<double>(report.texels) * 1e-6);
  std::printf("simulate: %zu frames x %zu cameras, render %.1f ms per frame per camera (wall; %.1f ms CPU), "
              "write %.1f ms per frame\n",
              report.frames, report.cameras, report.render_ms_per_image, report.render_cpu_ms_per_image,
              report.write_ms_per_frame);
  std::printf("simulate: %zu IMU samples, first frame %lld ns, last %lld ns, total %.1f s\n", report.imu_samples,
              static_cast<long long>(report.first_ns), static_cast<long long>(report.last_ns), report.total_seconds);
  std::printf("simulate: wrote %s (EuRoC layout%s)\n", args.out_dir.c_str(),
              spec.write_tum_layout ? " and TUM RGB-D files" : "");
  if (!args.preview.empty()) std::printf("simulate: preview %s\n", args.preview.c_str());
  std::fflush(stdout);
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto args = std::make_shared<SimulateArguments>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Render a synthetic multi-camera visual-inertial sequence into EuRoC (and TUM RGB-D) folders");
  cmd->add_option("--preset", args->preset, "sequence preset (see --list)");
  cmd->add_option("--out", args->out_dir, "output folder (created; an earlier simulation there is replaced)");
  cmd->add_option("--seconds", args->seconds, "duration in seconds (0 = the preset's default)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of world, trajectory, noise")->capture_default_str();
  CLI::Option* rate =
      cmd->add_option("--rate", args->rate_hz, "camera rate in Hz (default: the preset's, see --list)");
  cmd->add_option("--imu-rate", args->imu_rate_hz, "IMU rate in Hz")->capture_default_str();
  cmd->add_flag("--session2", args->session2, "second session: same world, other trajectory and lighting");
  cmd->add_option("--textures", args->textures, "folder of images to texture the surfaces with");
  cmd->add_option("--preview", args->preview, "write a contact sheet PNG of a few frames of every camera");
  cmd->add_option("--preview-frames", args->preview_frames, "frames per camera in the preview")->capture_default_str();
  cmd->add_option("--threads", args->threads, "worker threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--image-scale", args->image_scale, "scale every camera's resolution (e.g. 0.5)")
      ->capture_default_str();
  cmd->add_option("--texels-per-metre", args->texels_per_metre, "texture resolution")->capture_default_str();
  cmd->add_flag("--no-depth-noise", args->no_depth_noise, "write exact depth (no RGB-D noise model)");
  cmd->add_flag("--list", args->list, "list the presets and exit");
  cmd->callback([args, rate]() {
    args->rate_given = rate->count() > 0;
    run_simulate(*args);
  });
}

}  // namespace geoflow::app
