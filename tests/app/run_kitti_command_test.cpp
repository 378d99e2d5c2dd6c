// Runs the real `geoflow run` on KITTI odometry sequences: detected without --format or a config,
// a stereo rig, and bad input stopping the run with the file and line named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_runner.h"

namespace {

namespace fs = std::filesystem;
using cli_test::run_geoflow;
using cli_test::shell_quoted;

class RunKittiCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("geoflow_runkitti_") + info->name() + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(RunKittiCommandTest, MalformedCalibStopsTheRunNamingFileAndLine) {
  const fs::path seq = dir_ / "sequences" / "00";
  fs::create_directories(seq / "image_0");
  fs::create_directories(seq / "image_1");
  std::ofstream(seq / "calib.txt") << "P0: 700 0 600 0 0 700 180 0 0 0 1 0\nP1: 700 0 600 -380 0 700 180 0 0 0 1\n";
  std::ofstream(seq / "times.txt") << "0.0\n0.1\n";
  const cli_test::CliResult r =
      run_geoflow("run --dataset " + shell_quoted(seq.string()) + " --out " + shell_quoted(path("t.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find((seq / "calib.txt").string() + ":2: P1: expected 12 numbers"), std::string::npos) << r.output;
}

TEST_F(RunKittiCommandTest, RealPieceIsAStereoRunWithoutConfig) {
  const std::string sequence = GEOFLOW_SHARED_DIR "/data/kitti_odometry_piece/sequences/90";
  if (!fs::exists(sequence + "/calib.txt")) GTEST_SKIP() << "real KITTI odometry piece not found at " << sequence;
  const cli_test::CliResult r = run_geoflow("run --dataset " + shell_quoted(sequence) + " --out " +
                                            shell_quoted(path("t.txt")) + " --stats " + shell_quoted(path("s.json")) +
                                            " --deterministic --quiet --max-frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(kitti), 2 camera(s), 3 frames, mode stereo"), std::string::npos) << r.output;
  std::ifstream in(path("s.json"));
  std::stringstream ss;
  ss << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(ss.str());
  EXPECT_EQ(j["format"], "kitti");
  EXPECT_EQ(j["mode"], "stereo");
  EXPECT_EQ(j["cameras"], nlohmann::json::array({"cam0", "cam1"}));
  EXPECT_EQ(j["frames"], 3);
  // Stereo initialises a metric map from the first frame: the trajectory starts at frame 0 (t = 0).
  EXPECT_GE(j["frames_with_pose"].get<int>(), 1);
  std::ifstream traj(path("t.txt"));
  std::string first;
  while (std::getline(traj, first) && (first.empty() || first[0] == '#')) {
  }
  EXPECT_EQ(first.substr(0, first.find(' ')), "0.000000000") << first;
}

}  // namespace
