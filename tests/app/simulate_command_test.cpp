// Runs the real `geoflow simulate` and checks the folders it writes.
#include <gtest/gtest.h>

#include "cli_runner.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

namespace {
namespace fs = std::filesystem;

using SimRun = cli_test::CliResult;
SimRun run_geoflow_cli(const std::string& args) { return cli_test::run_geoflow(args); }

std::size_t count_lines(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) n += !line.empty();
  return n;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class SimulateCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("geoflow_simulate_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SimulateCommandTest, RoomMonoWritesAnEurocFolder) {
  const fs::path out = dir_ / "mono";
  const SimRun r = run_geoflow_cli("simulate --preset room-mono --seconds 0.3 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ms per frame per camera"), std::string::npos) << r.output;
  const fs::path cam0 = out / "mav0" / "cam0";
  ASSERT_TRUE(fs::exists(cam0 / "data.csv"));
  EXPECT_EQ(count_lines(cam0 / "data.csv"), 1u + 7u);  // header + 0, 50, ..., 300 ms
  const std::string csv = slurp(cam0 / "data.csv");
  EXPECT_EQ(csv.rfind("#timestamp [ns],filename\n1403715273262142976,1403715273262142976.png\n", 0), 0u) << csv;
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(cam0 / "data")) {
    ++pngs;
    const cv::Mat img = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(img.type(), CV_8UC1);
    EXPECT_EQ(img.cols, 752);
    EXPECT_EQ(img.rows, 480);
  }
  EXPECT_EQ(pngs, 7u);
  EXPECT_TRUE(fs::exists(cam0 / "sensor.yaml"));
  EXPECT_EQ(count_lines(out / "mav0" / "imu0" / "data.csv"), 1u + 61u);  // 200 Hz over 0.3 s
  EXPECT_TRUE(fs::exists(out / "mav0" / "imu0" / "sensor.yaml"));
  EXPECT_EQ(count_lines(out / "mav0" / "state_groundtruth_estimate0" / "data.csv"), 1u + 61u);
  EXPECT_TRUE(fs::exists(out / "camchain.yaml"));
  EXPECT_TRUE(fs::exists(out / "groundtruth_body.tum"));
  EXPECT_NE(slurp(out / "simulation.txt").find("complete: true"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "rgb.txt"));  // no TUM files without depth
}

// The TUM and EuRoC ground-truth files of a simulation agree exactly (what scripts/demo.sh
// checks). Two seconds, so that the body moves after its static first second and the
// alignment is defined.
TEST_F(SimulateCommandTest, GroundTruthFilesAgreeUnderEval) {
  const fs::path out = dir_ / "moving";
  const SimRun r = run_geoflow_cli("simulate --preset room-mono --seconds 2 --rate 5 --image-scale 0.25 "
                                   "--texels-per-metre 60 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const SimRun eval = run_geoflow_cli("eval --json --est '" + (out / "groundtruth_body.tum").string() + "' --gt '" +
                                      (out / "mav0" / "state_groundtruth_estimate0" / "data.csv").string() + "'");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const nlohmann::json j = nlohmann::json::parse(eval.output);
  EXPECT_LT(j["ate"]["se3"]["rmse"].get<double>(), 1e-9) << eval.output;
}

TEST_F(SimulateCommandTest, UnknownPresetFailsWithTheValidNames) {
  const SimRun r = run_geoflow_cli("simulate --preset room-octo --out '" + (dir_ / "x").string() + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown preset 'room-octo'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("room-rig3-fisheye"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x" / "mav0"));
}

TEST_F(SimulateCommandTest, BadArgumentsFail) {
  EXPECT_NE(run_geoflow_cli("simulate --preset room-mono").exit_code, 0);  // no --out
  EXPECT_NE(run_geoflow_cli("simulate --preset room-mono --out '" + dir_.string() + "' --rate 0").exit_code, 0);
  EXPECT_NE(run_geoflow_cli("simulate --preset room-mono --out '" + dir_.string() + "' --seconds -1").exit_code, 0);
  EXPECT_NE(run_geoflow_cli("simulate --preset room-mono --out '" + dir_.string() + "' --textures /nonexistent/dir")
                .exit_code,
            0);
  // A folder with someone else's files is left alone.
  fs::create_directories(dir_ / "foreign");
  { std::ofstream(dir_ / "foreign" / "notes.txt") << "mine"; }
  const SimRun r = run_geoflow_cli("simulate --preset room-mono --seconds 0.1 --out '" + (dir_ / "foreign").string() + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("refusing"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "foreign" / "notes.txt"));
}

TEST_F(SimulateCommandTest, ListNamesEveryPreset) {
  const SimRun r = run_geoflow_cli("simulate --list");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"room-mono", "room-stereo", "room-rig3-fisheye", "rig5-pinhole", "corridor-loop-rig3",
                           "room-rgbd", "room-rig3-blackout", "room-rig3-lighting"}) {
    EXPECT_NE(r.output.find(name), std::string::npos) << name;
  }
}

TEST_F(SimulateCommandTest, PreviewIsAContactSheetOfEveryCamera) {
  const fs::path out = dir_ / "fish";
  const fs::path preview = dir_ / "preview.png";
  const SimRun r = run_geoflow_cli("simulate --preset room-rig3-fisheye --seconds 0.2 --image-scale 0.25 "
                                   "--texels-per-metre 60 --threads 1 --out '" +
                                   out.string() + "' --preview '" + preview.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat sheet = cv::imread(preview.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(sheet.empty());
  EXPECT_EQ(sheet.cols, 4 * 320);  // 4 frames
  EXPECT_EQ(sheet.rows, 3 * 240);  // 3 cameras
  EXPECT_TRUE(fs::exists(out / "mav0" / "cam2" / "data.csv"));
}

TEST_F(SimulateCommandTest, RgbdWritesBothLayouts) {
  const fs::path out = dir_ / "rgbd";
  const SimRun r = run_geoflow_cli("simulate --preset room-rgbd --seconds 0.1 --image-scale 0.25 "
                                   "--texels-per-metre 60 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"rgb.txt", "depth.txt", "groundtruth.txt", "accelerometer.txt", "camchain.yaml",
                        "mav0/depth0/data.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_EQ(count_lines(out / "rgb.txt"), 2u + 3u);  // two comment lines + 3 frames
  const std::string first = std::to_string(1403715273262142976LL) + ".png";
  const cv::Mat depth = cv::imread((out / "depth" / first).string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth.type(), CV_16UC1);
  EXPECT_GT(cv::countNonZero(depth), static_cast<int>(depth.total() / 2));
}

}  // namespace
