// Runs the real `geoflow run` on bad input and on a tiny rendered sequence.
#include <gtest/gtest.h>

#include "cli_runner.h"
#include "tiny_dataset.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using Result = cli_test::CliResult;
Result geoflow(const std::string& args) { return cli_test::run_geoflow(args); }

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class RunCommandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = cli_test::make_scratch_dir("geoflow_runcmd_");
  }
  static void TearDownTestSuite() {
    cli_test::remove_scratch_dir(&dir_);
  }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  // The shared 3 s stereo recording at 0.4 resolution (tiny_dataset.h).
  static std::string tiny_dataset() { return cli_test::tiny_room_stereo_dataset(); }
  static fs::path* dir_;
};

fs::path* RunCommandTest::dir_ = nullptr;

TEST_F(RunCommandTest, MissingDatasetFailsWithAMessage) {
  const Result r = geoflow("run --dataset '" + path("nowhere") + "' --out '" + path("t.txt") + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not found"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("t.txt")));
}

TEST_F(RunCommandTest, FolderThatIsNoDatasetFails) {
  fs::create_directories(path("empty"));
  const Result r = geoflow("run --dataset '" + path("empty") + "' --out '" + path("t.txt") + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("mav0"), std::string::npos) << r.output;
}

TEST_F(RunCommandTest, BadConfigFailsNamingTheKey) {
  std::ofstream(path("bad.yaml")) << "tracking:\n  klt_windw: 21\n";
  const Result r = geoflow("run --dataset '" + tiny_dataset() + "' --config '" + path("bad.yaml") + "' --out '" +
                           path("t.txt") + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("klt_windw"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
}

TEST_F(RunCommandTest, MissingOutIsAUsageError) {
  const Result r = geoflow("run --dataset '" + tiny_dataset() + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
}

TEST_F(RunCommandTest, TinyRunWritesTrajectoryAndStats) {
  const std::string traj = path("traj.txt"), stats = path("stats.json");
  const Result r = geoflow("run --dataset '" + tiny_dataset() + "' --out '" + traj + "' --stats '" + stats +
                           "' --deterministic --max-frames 40");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Summary lines.
  EXPECT_NE(r.output.find("frames 40"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("keyframes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ms per frame"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stereo-inertial"), std::string::npos) << r.output;
  // Not a terminal: plain progress lines, no carriage returns.
  EXPECT_NE(r.output.find("run: ["), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos);

  // TUM trajectory: 8 numbers per line, increasing times.
  std::ifstream in(traj);
  std::string line;
  int poses = 0;
  double last_t = -1.0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double v[8];
    for (double& x : v) ASSERT_TRUE(static_cast<bool>(s >> x)) << line;
    EXPECT_GT(v[0], last_t);
    last_t = v[0];
    ++poses;
  }
  EXPECT_GE(poses, 30);
  EXPECT_LE(poses, 40);

  const nlohmann::json j = nlohmann::json::parse(read_file(stats));
  for (const char* key : {"mode", "deterministic", "cameras", "frames", "frames_with_pose", "frames_lost",
                          "tracking_losses", "maps", "keyframes", "keyframes_created", "points", "wall_s",
                          "frames_per_second", "stages", "ms_per_frame", "tracked_features", "tracked_points",
                          "status_counts", "dataset", "format", "trajectory_file", "trajectory_poses"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames"].get<int>(), 40);
  EXPECT_EQ(j["mode"], "stereo-inertial");
  EXPECT_TRUE(j["deterministic"].get<bool>());
  EXPECT_EQ(j["trajectory_poses"].get<int>(), poses);
  for (const char* stage : {"extraction", "flow", "stage1", "stage2", "motion_ba", "tracking", "tracking_cpu", "local_ba",
                            "local_mapping", "frame"}) {
    ASSERT_TRUE(j["stages"].contains(stage)) << stage;
    EXPECT_TRUE(j["stages"][stage].contains("median_ms")) << stage;
    EXPECT_TRUE(j["stages"][stage].contains("p95_ms")) << stage;
  }
  EXPECT_EQ(j["stages"]["tracking"]["count"].get<int>(), 40);
  EXPECT_GT(j["keyframes"].get<int>(), 0);
  EXPECT_GT(j["points"].get<int>(), 0);
  ASSERT_EQ(j["tracked_features"].size(), 2u);
  EXPECT_GT(j["tracked_features"][0]["median"].get<double>(), 0.0);
}

TEST_F(RunCommandTest, DeterministicRunsWriteIdenticalFiles) {
  const std::string a = path("det_a.txt"), b = path("det_b.txt");
  for (const std::string& out : {a, b}) {
    const Result r = geoflow("run --dataset '" + tiny_dataset() + "' --deterministic --quiet --out '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const std::string ta = read_file(a), tb = read_file(b);
  EXPECT_GT(ta.size(), 1000u);
  EXPECT_TRUE(ta == tb) << "two --deterministic runs wrote different trajectories";
}

TEST_F(RunCommandTest, CameraCountAndNoImuSelectTheMode) {
  std::ofstream(path("mono.yaml")) << "dataset:\n  camera_count: 1\n";
  const Result r = geoflow("run --dataset '" + tiny_dataset() + "' --config '" + path("mono.yaml") +
                           "' --no-imu --deterministic --max-frames 10 --out '" + path("mono.txt") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("mode monocular "), std::string::npos) << r.output;
}

// --pace hands frames over at the sensor's rate to the realtime threads: 20 frames of a 20 Hz
// sequence run and are tracked, every frame either processed or counted as dropped (how many
// drop depends on the machine); with --deterministic (no threads to pace) it is refused.
TEST_F(RunCommandTest, PaceFeedsTheRealtimeModeAndIsRefusedWhenDeterministic) {
  const Result r = geoflow("run --dataset '" + tiny_dataset() + "' --pace --quiet --max-frames 20 --out '" +
                           path("paced.txt") + "' --stats '" + path("paced.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("realtime"), std::string::npos) << r.output;
  EXPECT_GT(read_file(path("paced.txt")).size(), 100u);
  const nlohmann::json stats = nlohmann::json::parse(read_file(path("paced.json")));
  EXPECT_EQ(stats["frames"].get<int>() + stats["frames_dropped"].get<int>(), 20);
  EXPECT_LT(stats["frames_dropped"].get<int>(), 20);  // the first frame is never dropped
  // Not paced: nothing is dropped.
  const Result unpaced = geoflow("run --dataset '" + tiny_dataset() + "' --quiet --max-frames 20 --out '" +
                                 path("unpaced.txt") + "' --stats '" + path("unpaced.json") + "'");
  ASSERT_EQ(unpaced.exit_code, 0) << unpaced.output;
  EXPECT_EQ(nlohmann::json::parse(read_file(path("unpaced.json")))["frames_dropped"].get<int>(), 0);
  const Result refused = geoflow("run --dataset '" + tiny_dataset() + "' --pace --deterministic --out '" +
                                 path("refused.txt") + "'");
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find("--pace"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(path("refused.txt")));
}

}  // namespace
