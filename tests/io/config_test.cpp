#include "io/config.h"

#include <gtest/gtest.h>

#include "io/io_test_util.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::TempDir;
using test::write_file;

std::string what(const std::exception& e) { return e.what(); }

TEST(SystemConfig, DefaultsAreTheDocumentedOnes) {
  const SystemConfig c = default_system_config();
  EXPECT_EQ(c.dataset.format, "euroc");
  EXPECT_EQ(c.dataset.sync_tolerance_ms, 2.0);
  EXPECT_EQ(c.features.frontend, "orb");
  EXPECT_EQ(c.features.max_keypoints_per_camera, 500);
  EXPECT_EQ(c.features.pyramid_levels, 8);
  EXPECT_EQ(c.features.scale_factor, 1.2);
  EXPECT_EQ(c.features.fast_threshold, 20);
  EXPECT_EQ(c.features.min_fast_threshold, 7);
  EXPECT_EQ(c.tracking.klt_window, 21);
  EXPECT_EQ(c.tracking.klt_levels, 3);
  EXPECT_EQ(c.mapping.local_window_size, 10);
  EXPECT_TRUE(c.loop.enabled);
  EXPECT_EQ(c.loop.min_inliers, 30);
  EXPECT_EQ(c.depth.depth_scale, 5000.0);
  EXPECT_EQ(c.output.trajectory_frame, "body");
  EXPECT_TRUE(c.imu.use_imu);
  EXPECT_FALSE(c.imu.gyroscope_noise_density.has_value());
  EXPECT_EQ(c.imu.gravity_magnitude, kGravityMagnitude);
  EXPECT_NO_THROW(validate_system_config(c));
}

TEST(SystemConfig, LoadsValuesAndMarksThemInDescribe) {
  TempDir dir;
  const std::string path = dir.file("geoflow.yaml");
  write_file(path,
             "dataset:\n  format: tum\n  sync_tolerance_ms: 5\n  start_s: 1.5\n  end_s: 10\n"
             "imu:\n  use_imu: false\n  gyroscope_noise_density: 2.5e-4\n"
             "features:\n  frontend: nn\n  max_keypoints_per_camera: 1000\n"
             "loop:\n  enabled: no\n"
             "output:\n  trajectory_frame: camera\n");
  const SystemConfig c = load_system_config(path);
  EXPECT_EQ(c.source, path);
  EXPECT_EQ(c.dataset.format, "tum");
  EXPECT_EQ(c.dataset.sync_tolerance_ms, 5.0);
  EXPECT_FALSE(c.imu.use_imu);
  ASSERT_TRUE(c.imu.gyroscope_noise_density.has_value());
  EXPECT_EQ(*c.imu.gyroscope_noise_density, 2.5e-4);
  EXPECT_EQ(c.features.frontend, "nn");
  EXPECT_EQ(c.features.max_keypoints_per_camera, 1000);
  EXPECT_EQ(c.features.pyramid_levels, 8);  // not in the file: default
  EXPECT_FALSE(c.loop.enabled);
  EXPECT_EQ(c.output.trajectory_frame, "camera");

  const std::string text = c.describe();
  EXPECT_NE(text.find(path), std::string::npos);
  EXPECT_NE(text.find("dataset:\n  format: tum  *\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  pyramid_levels: 8\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  max_keypoints_per_camera: 1000  *\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  gyroscope_random_walk: (dataset value)\n"), std::string::npos) << text;
  for (const char* section : {"run:", "dataset:", "imu:", "features:", "tracking:", "mapping:", "loop:", "depth:", "output:"}) {
    EXPECT_NE(text.find(std::string("\n") + section + "\n"), std::string::npos) << section;
  }

  const DatasetReaderOptions o = c.reader_options();
  EXPECT_EQ(o.sync_tolerance_ns, 5'000'000);
  EXPECT_EQ(o.start_offset_ns, 1'500'000'000);
  EXPECT_EQ(o.end_offset_ns, 10'000'000'000);
  EXPECT_EQ(o.depth_scale, 5000.0);
  EXPECT_EQ(default_system_config().reader_options().end_offset_ns, -1);

  ImuNoise dataset_noise;
  dataset_noise.gyroscope_random_walk = 7e-6;
  const ImuNoise applied = c.imu.apply_overrides(dataset_noise);
  EXPECT_EQ(applied.gyroscope_noise_density, 2.5e-4);
  EXPECT_EQ(applied.gyroscope_random_walk, 7e-6);
}

TEST(SystemConfig, DefaultsDescribeListsEveryOption) {
  const std::string text = default_system_config().describe();
  EXPECT_NE(text.find("every value is a default"), std::string::npos);
  EXPECT_EQ(text.find('*'), std::string::npos);
  EXPECT_NE(text.find("  scale_factor: 1.2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  depth_scale: 5000.0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  enabled: true\n"), std::string::npos) << text;
}

TEST(SystemConfig, YamlRoundTrip) {
  SystemConfig c = default_system_config();
  c.run.seed = 123456789012345LL;
  c.dataset.format = "tum";
  c.dataset.end_s = 12.25;
  c.dataset.tum_intrinsics = "fr2";
  c.imu.accelerometer_random_walk = 1.0 / 3.0;
  c.features.scale_factor = 1.0 + 1.0 / 7.0;
  c.features.nn_model_dir = "/models/my models";
  c.tracking.klt_window = 15;
  c.loop.global_ba = false;
  c.depth.max_depth_m = 4.5;
  TempDir dir;
  const std::string path = dir.file("round.yaml");
  write_file(path, system_config_to_yaml(c));
  const SystemConfig back = load_system_config(path);
  EXPECT_EQ(system_config_to_yaml(back), system_config_to_yaml(c));
  EXPECT_EQ(back.run.seed, c.run.seed);
  EXPECT_EQ(back.features.scale_factor, c.features.scale_factor);
  EXPECT_EQ(back.features.nn_model_dir, "/models/my models");
  EXPECT_EQ(*back.imu.accelerometer_random_walk, 1.0 / 3.0);
  EXPECT_FALSE(back.imu.gyroscope_noise_density.has_value());
  EXPECT_FALSE(back.loop.global_ba);
  // The default config also round-trips (optional overrides stay unset).
  EXPECT_EQ(system_config_to_yaml(parse_system_config(system_config_to_yaml(SystemConfig()), "d.yaml")),
            system_config_to_yaml(SystemConfig()));
}

TEST(SystemConfig, EmptyFileAndEmptySectionsGiveDefaults) {
  EXPECT_EQ(system_config_to_yaml(parse_system_config("", "empty.yaml")), system_config_to_yaml(SystemConfig()));
  EXPECT_EQ(system_config_to_yaml(parse_system_config("imu:\nloop:\n", "e.yaml")), system_config_to_yaml(SystemConfig()));
}

TEST(SystemConfigErrors, UnknownKeyNamesFileKeyAndLine) {
  TempDir dir;
  const std::string path = dir.file("typo.yaml");
  write_file(path, "features:\n  max_keypoints_per_camera: 800\n  pyramid_level: 4\n");
  const InputError e = expect_input_error([&] { load_system_config(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(what(e).find("unknown key 'features.pyramid_level'"), std::string::npos) << what(e);
  EXPECT_NE(what(e).find("pyramid_levels"), std::string::npos) << what(e);  // lists the right name
}

TEST(SystemConfigErrors, UnknownSection) {
  const InputError e = expect_input_error([] { parse_system_config("dataset:\n  format: euroc\ntraking:\n  klt_window: 21\n", "s.yaml"); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(what(e).find("unknown key 'traking'"), std::string::npos) << what(e);
}

TEST(SystemConfigErrors, RangesTypesChoicesAndConsistency) {
  struct Case {
    std::string yaml;
    std::string message;
    int line;
  };
  const std::vector<Case> cases = {
      {"features:\n  scale_factor: 1.0\n", "features.scale_factor: must be in (1.0, 4.0], got 1.0", 2},
      {"features:\n  pyramid_levels: 0\n", "features.pyramid_levels: must be in [1, 16], got 0", 2},
      {"features:\n  frontend: sift\n", "features.frontend: must be one of orb | nn, got 'sift'", 2},
      {"features:\n  fast_threshold: high\n", "features.fast_threshold: expected an integer, got 'high'", 2},
      {"dataset:\n  sync_tolerance_ms: -1\n", "dataset.sync_tolerance_ms: must be in [0.0, 1000.0]", 2},
      {"dataset:\n  format: kitty\n", "must be one of euroc | tum | kitti", 2},
      {"imu:\n  gyroscope_noise_density: -1e-4\n", "imu.gyroscope_noise_density: must be > 0.0", 2},
      {"imu:\n  use_imu: 3\n", "imu.use_imu: expected true or false", 2},
      {"loop:\n  min_inliers: .nan\n", "loop.min_inliers", 2},
      {"depth:\n  depth_scale: .nan\n", "depth.depth_scale: value is NaN", 2},
      {"output:\n  trajectory_frame: world\n", "output.trajectory_frame: must be one of body | camera", 2},
      {"features:\n  fast_threshold: 10\n  min_fast_threshold: 12\n", "features.min_fast_threshold: must be <= fast_threshold (10), got 12", 3},
      {"tracking:\n  klt_window: 20\n", "tracking.klt_window: must be odd, got 20", 2},
      {"dataset:\n  start_s: 5\n  end_s: 4\n", "dataset.end_s: must be > start_s", 3},
      {"depth:\n  min_depth_m: 5\n  max_depth_m: 4\n", "depth.min_depth_m: must be < max_depth_m", 2},
      {"features: [1, 2]\n", "features: expected a map of options", 1},
      {"[1, 2]\n", "expected a map of sections", 1},
  };
  for (const Case& c : cases) {
    const InputError e = expect_input_error([&] { parse_system_config(c.yaml, "cfg.yaml"); });
    EXPECT_EQ(e.file(), "cfg.yaml") << c.yaml;
    EXPECT_NE(what(e).find(c.message), std::string::npos) << c.yaml << " -> " << what(e);
    EXPECT_EQ(e.line(), c.line) << c.yaml << " -> " << what(e);
  }
}

TEST(SystemConfigErrors, MissingAndMalformedFiles) {
  const InputError missing = expect_input_error([] { load_system_config("/no/such/config.yaml"); });
  EXPECT_EQ(missing.file(), "/no/such/config.yaml");
  TempDir dir;
  const std::string path = dir.file("bad.yaml");
  write_file(path, "dataset:\n  format: [euroc\n");
  const InputError bad = expect_input_error([&] { load_system_config(path); });
  EXPECT_EQ(bad.file(), path);
  EXPECT_NE(what(bad).find("malformed YAML"), std::string::npos);
}

TEST(SystemConfigErrors, ValidateCatchesBadValuesSetInCode) {
  SystemConfig c;
  c.features.scale_factor = 0.5;
  try {
    validate_system_config(c);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(what(e).find("features.scale_factor"), std::string::npos) << what(e);
  }
  c = SystemConfig();
  c.mapping.keyframe_parallax_px = std::nan("");
  EXPECT_THROW(validate_system_config(c), Error);
  c = SystemConfig();
  c.features.min_fast_threshold = 30;
  EXPECT_THROW(validate_system_config(c), Error);
  c = SystemConfig();
  c.dataset.format = "bag";
  EXPECT_THROW(validate_system_config(c), Error);
}

}  // namespace
}  // namespace geoflow
