// Runs the real `geoflow eval` with KITTI poses files as ground truth: stamps from the sequence's
// times.txt (found in the official layout or given with --gt-times) and the KITTI metric.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.h"

namespace {

namespace fs = std::filesystem;
using cli_test::run_geoflow;
using cli_test::shell_quoted;

constexpr int kFrames = 300;  // 1 m per frame: ~300 m, so the devkit's 100 and 200 m fit

class EvalKittiCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("geoflow_evalkitti_") + info->name() + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "dataset" / "poses");
    fs::create_directories(dir_ / "dataset" / "sequences" / "03");
    poses_ = (dir_ / "dataset" / "poses" / "03.txt").string();
    times_ = (dir_ / "dataset" / "sequences" / "03" / "times.txt").string();
    est_ = (dir_ / "est.txt").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Ground truth: forward along z (1 m per frame) with a gentle lateral wave, heading fixed; the
  // estimate (TUM, at the same stamps) is the ground truth scaled by `scale`.
  void write_sequence(double scale) {
    std::ofstream poses(poses_), times(times_), est(est_);
    for (int i = 0; i < kFrames; ++i) {
      const double x = 5.0 * std::sin(0.02 * i), y = 0.0, z = 1.0 * i;
      char line[256];
      std::snprintf(line, sizeof(line), "1 0 0 %.9e 0 1 0 %.9e 0 0 1 %.9e\n", x, y, z);
      poses << line;
      std::snprintf(line, sizeof(line), "%e\n", 0.1 * i);
      times << line;
      std::snprintf(line, sizeof(line), "%.9f %.9f %.9f %.9f 0 0 0 1\n", 0.1 * i, scale * x, scale * y, scale * z);
      est << line;
    }
  }

  fs::path dir_;
  std::string poses_, times_, est_;
};

TEST_F(EvalKittiCommandTest, PosesFileWithTimesFromTheLayoutAndTheKittiMetric) {
  write_sequence(1.02);
  const cli_test::CliResult r = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(poses_) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["gt_format"], "kitti");
  EXPECT_EQ(fs::path(j["gt_times_file"].get<std::string>()), fs::path(times_));
  EXPECT_EQ(j["matched"]["count"].get<int>(), kFrames);
  EXPECT_EQ(j["matched"]["gt_count"].get<int>(), kFrames);
  // 2 % too long: Sim3 removes it, the KITTI metric reports it.
  EXPECT_NEAR(j["ate"]["sim3"]["scale"].get<double>(), 1.0 / 1.02, 1e-6);
  EXPECT_LT(j["ate"]["sim3"]["rmse"].get<double>(), 1e-5);
  const nlohmann::json& k = j["kitti"];
  EXPECT_EQ(k["lengths_m"], nlohmann::json::array({100.0, 200.0}));
  EXPECT_EQ(k["devkit_lengths"], true);
  EXPECT_EQ(k["step"], 10);
  EXPECT_GT(k["count"].get<int>(), 0);
  EXPECT_NEAR(k["trans_err_percent"].get<double>(), 2.0, 0.05);
  EXPECT_LT(k["rot_err_deg_per_100m"].get<double>(), 1e-4);
  ASSERT_EQ(k["per_length"].size(), 2u);
  EXPECT_EQ(k["per_length"][0]["length_m"], 100.0);

  const cli_test::CliResult text = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(poses_));
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("ground-truth times: " + times_), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("KITTI metric: lengths 100,200 m"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("KITTI metric: trans err 2.0"), std::string::npos) << text.output;
}

TEST_F(EvalKittiCommandTest, TimesGivenWithGtTimesOrMissing) {
  write_sequence(1.0);
  const std::string elsewhere = (dir_ / "poses_copy.txt").string();
  fs::copy_file(poses_, elsewhere);
  // Not in the official layout: the times cannot be found.
  const cli_test::CliResult missing = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(elsewhere));
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find(elsewhere), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("--gt-times"), std::string::npos) << missing.output;

  const cli_test::CliResult given = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(elsewhere) +
                                                " --gt-times " + shell_quoted(times_) + " --json");
  ASSERT_EQ(given.exit_code, 0) << given.output;
  const nlohmann::json j = nlohmann::json::parse(given.output);
  EXPECT_LT(j["ate"]["se3"]["rmse"].get<double>(), 1e-5);
  EXPECT_LT(j["kitti"]["trans_err_percent"].get<double>(), 1e-4);
}

TEST_F(EvalKittiCommandTest, BadPosesAndMisusedFlagsAreErrors) {
  write_sequence(1.0);
  // One pose more than times.txt has.
  std::ofstream(poses_, std::ios::app) << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  const cli_test::CliResult extra = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(poses_));
  EXPECT_EQ(extra.exit_code, 1) << extra.output;
  EXPECT_NE(extra.output.find(poses_ + ": has 301 poses but"), std::string::npos) << extra.output;

  // --gt-times with stamped (TUM) ground truth.
  const cli_test::CliResult tum = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(est_) +
                                              " --gt-times " + shell_quoted(times_));
  EXPECT_EQ(tum.exit_code, 1) << tum.output;
  EXPECT_NE(tum.output.find("--gt-times is for KITTI poses files"), std::string::npos) << tum.output;

  // A KITTI poses file given as the estimate.
  const cli_test::CliResult est = run_geoflow("eval --est " + shell_quoted(poses_) + " --gt " + shell_quoted(poses_));
  EXPECT_EQ(est.exit_code, 1) << est.output;
  EXPECT_NE(est.output.find("the estimate must be TUM"), std::string::npos) << est.output;
}

TEST_F(EvalKittiCommandTest, KittiMetricOnRequestForStampedGroundTruth) {
  write_sequence(1.0);
  const cli_test::CliResult plain = run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(est_) + " --json");
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  EXPECT_FALSE(nlohmann::json::parse(plain.output).contains("kitti"));
  const cli_test::CliResult asked =
      run_geoflow("eval --est " + shell_quoted(est_) + " --gt " + shell_quoted(est_) + " --kitti-metric --json");
  ASSERT_EQ(asked.exit_code, 0) << asked.output;
  const nlohmann::json j = nlohmann::json::parse(asked.output);
  EXPECT_EQ(j["gt_format"], "stamped");
  EXPECT_EQ(j["kitti"]["trans_err_percent"].get<double>(), 0.0);
}

}  // namespace
