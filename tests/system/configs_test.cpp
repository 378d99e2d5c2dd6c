// Every file in configs/ loads through load_system_config, and the presets say what they are for.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "io/config.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> config_files() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(GEOFLOW_SOURCE_DIR) / "configs")) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

bool has_key(const SystemConfig& c, const std::string& key) {
  return std::find(c.keys_from_file.begin(), c.keys_from_file.end(), key) != c.keys_from_file.end();
}

TEST(Configs, EveryFileLoadsAndValidates) {
  const std::vector<fs::path> files = config_files();
  ASSERT_GE(files.size(), 10u);
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    SystemConfig c;
    ASSERT_NO_THROW(c = load_system_config(file.string()));
    EXPECT_NO_THROW(validate_system_config(c));
    EXPECT_EQ(c.source, file.string());
    EXPECT_FALSE(c.keys_from_file.empty());
    // Written back and read again it is the same configuration.
    const SystemConfig again = parse_system_config(system_config_to_yaml(c), "roundtrip");
    EXPECT_EQ(system_config_to_yaml(again), system_config_to_yaml(c));
  }
}

// Loop closure is on in every sensor mode (issue 14): a preset that turns it off must be a
// deliberate exception, and there is none today.
TEST(Configs, EveryPresetClosesLoops) {
  for (const fs::path& file : config_files()) {
    SCOPED_TRACE(file.string());
    const SystemConfig c = load_system_config(file.string());
    EXPECT_TRUE(c.loop.enabled);
    EXPECT_TRUE(c.loop.vocabulary.empty()) << "a preset uses the build's default vocabulary";
  }
}

TEST(Configs, RequiredPresetsExist) {
  for (const char* name :
       {"euroc_mono_inertial.yaml", "euroc_stereo_inertial.yaml", "tum_rgbd.yaml", "hilti2022_multicam.yaml",
        "sim_room_mono.yaml", "sim_room_stereo.yaml", "sim_room_rig3_fisheye.yaml", "sim_rig5_pinhole.yaml",
        "sim_room_rgbd.yaml", "sim_room_rig3_blackout.yaml"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(GEOFLOW_SOURCE_DIR) / "configs" / name)) << name;
  }
}

TEST(Configs, PresetsSelectTheirSensors) {
  const fs::path dir = fs::path(GEOFLOW_SOURCE_DIR) / "configs";
  const SystemConfig mono = load_system_config((dir / "euroc_mono_inertial.yaml").string());
  EXPECT_EQ(mono.dataset.camera_count, 1);
  EXPECT_TRUE(mono.imu.use_imu);
  const SystemConfig stereo = load_system_config((dir / "euroc_stereo_inertial.yaml").string());
  EXPECT_EQ(stereo.dataset.camera_count, 2);
  const SystemConfig tum = load_system_config((dir / "tum_rgbd.yaml").string());
  EXPECT_EQ(tum.dataset.format, "tum");
  EXPECT_FALSE(tum.imu.use_imu);
  EXPECT_TRUE(tum.depth.use_depth);
  EXPECT_EQ(tum.output.trajectory_frame, "camera");
  const SystemConfig hilti = load_system_config((dir / "hilti2022_multicam.yaml").string());
  EXPECT_EQ(hilti.dataset.camera_count, 0);
  ASSERT_TRUE(hilti.imu.gyroscope_noise_density.has_value());
  EXPECT_TRUE(has_key(hilti, "imu.gyroscope_noise_density"));
  const SystemConfig rgbd = load_system_config((dir / "sim_room_rgbd.yaml").string());
  EXPECT_TRUE(rgbd.depth.use_depth);
  EXPECT_EQ(rgbd.dataset.format, "euroc");
}

}  // namespace
}  // namespace geoflow
