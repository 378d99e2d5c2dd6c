// A small vocabulary (k = 10, L = 5 by default) for the loop-closure tests, trained on views of ANOTHER
// corridor world (seed 2, other textures and boxes) through the corridor-loop-rig3 fisheyes at
// half resolution, with the ORB settings the system derives for that rig; cached in the build.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "features/orb/orb_frontend.h"
#include "features/orb/vocabulary_io.h"
#include "features/orb/vocabulary_training.h"
#include "io/config.h"
#include "sim/render.h"
#include "sim/sequence_presets.h"
#include "sim/texture.h"
#include "system/rig_defaults.h"

namespace geoflow::test {

inline std::string corridor_vocabulary_file(int levels = 5, int frames = 40) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(GEOFLOW_BINARY_DIR) / "test_data" / "system";
  fs::create_directories(dir);
  const fs::path path =
      dir / ("vocabulary_corridor2_k10_L" + std::to_string(levels) + "_f" + std::to_string(frames) + "_v2.bin");
  if (fs::exists(path)) return path.string();

  SequenceOptions options;
  options.seed = 2;
  options.seconds = 30.0;
  options.image_scale = 0.5;
  const SequenceSpec spec = make_sequence_preset("corridor-loop-rig3", options);
  const SceneTextures textures(spec.world, spec.textures);
  RenderOptions render = spec.render;
  render.threads = 2;
  const RigRenderer renderer(spec.world, textures, spec.rig, render);
  const SystemConfig config = adapt_config_to_rig(default_system_config(), spec.rig);
  OrbOptions orb_options;
  orb_options.max_keypoints = config.features.max_keypoints_per_camera;
  orb_options.levels = config.features.pyramid_levels;
  orb_options.scale_factor = static_cast<float>(config.features.scale_factor);
  orb_options.fast_threshold = config.features.fast_threshold;
  orb_options.min_fast_threshold = config.features.min_fast_threshold;
  orb_options.cell_size = config.features.grid_cell_px;
  const OrbFrontend orb(orb_options);

  // Multi-frames spread over the lap (past the static start).
  std::vector<cv::Mat> images;
  const int64_t t0 = spec.trajectory->start_ns() + 2000000000, t1 = spec.trajectory->end_ns();
  for (int i = 0; i < frames; ++i) {
    const SE3 T_w_b = spec.trajectory->at(t0 + (t1 - t0) / frames * i).T_w_b;
    for (std::size_t k = 0; k < spec.rig.size(); ++k) {
      const RenderedView view = renderer.render(k, T_w_b, CameraLighting(), 9000 + 10 * i + k);
      FeatureSet f;
      orb.extract(view.image, renderer.valid_mask(k), &f);
      images.push_back(f.descriptors);
    }
  }
  VocabularyTrainingOptions training;
  training.branching = 10;
  training.levels = levels;
  training.seed = 7;
  training.threads = 2;
  const Vocabulary vocabulary = train_vocabulary(images, training).vocabulary;
  const std::string tmp = path.string() + ".tmp" + std::to_string(::getpid());
  save_vocabulary_binary(tmp, vocabulary);
  fs::rename(tmp, path);
  return path.string();
}

}  // namespace geoflow::test
