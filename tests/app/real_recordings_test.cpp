// Accuracy on the real recordings of ../shared/data (skipped where they are absent): the whole
// `geoflow run` as a user starts it, scored by the run's own ground-truth comparison.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_runner.h"
#include "io/trajectory.h"

namespace {

namespace fs = std::filesystem;
using cli_test::run_geoflow;
using cli_test::shell_quoted;

// The ground-truth pose nearest in time (TUM's motion capture runs at 100 Hz).
geoflow::SE3 nearest_pose(const geoflow::Trajectory& truth, int64_t t_ns) {
  const auto later = std::lower_bound(truth.begin(), truth.end(), t_ns,
                                      [](const geoflow::StampedPose& p, int64_t t) { return p.t_ns < t; });
  if (later == truth.begin()) return later->T_w_b;
  if (later == truth.end()) return truth.back().T_w_b;
  const auto earlier = std::prev(later);
  return (t_ns - earlier->t_ns <= later->t_ns - t_ns) ? earlier->T_w_b : later->T_w_b;
}

class RealRecordingsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("geoflow_real_") + info->name() + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  nlohmann::json run(const std::string& dataset, const std::string& extra) const {
    const std::string stats = (dir_ / "s.json").string();
    const cli_test::CliResult r =
        run_geoflow("run --dataset " + shell_quoted(dataset) + " --out " + shell_quoted((dir_ / "t.txt").string()) +
                    " --stats " + shell_quoted(stats) + " --deterministic --quiet" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::ifstream in(stats);
    std::stringstream ss;
    ss << in.rdbuf();
    return nlohmann::json::parse(ss.str());
  }
  // ATE 6-DoF of the last run's trajectory against `gt` (geoflow eval --json).
  double ate_se3(const std::string& gt) const {
    const cli_test::CliResult r =
        run_geoflow("eval --est " + shell_quoted((dir_ / "t.txt").string()) + " --gt " + shell_quoted(gt) + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const std::string json = r.output.substr(r.output.find('{'));
    return nlohmann::json::parse(json)["ate"]["se3"]["rmse"].get<double>();
  }
  fs::path dir_;
};

TEST_F(RealRecordingsTest, KittiPieceIsTrackedWithoutLossAtItsStereoScale) {
  const std::string sequence = GEOFLOW_SHARED_DIR "/data/kitti_odometry_piece/sequences/90";
  if (!fs::exists(sequence + "/calib.txt")) GTEST_SKIP() << "real KITTI odometry piece not found at " << sequence;
  const nlohmann::json j = run(sequence, "");
  EXPECT_EQ(j["tracking_losses"], 0);
  EXPECT_EQ(j["maps"], 1);
  EXPECT_EQ(j["frames_with_pose"], 51);
  // 1.12 m over 52 m with the sub-pixel stereo matches, 1.42 m before them; most of it is scale
  // (7-DoF 0.31 m, scale 0.93): this piece's stereo calibration and ground truth disagree by 4-6 %
  // (docs/results.md), so a perfect stereo system would score ~0.6 m 6-DoF here.
  EXPECT_LT(j["ate_se3_rmse_m"].get<double>(), 1.25);
  EXPECT_LT(j["ate_sim3_rmse_m"].get<double>(), 0.35);
}

TEST_F(RealRecordingsTest, TumFr1RpyKeepsOneMapAndAPoseForEveryFrame) {
  const std::string dataset = GEOFLOW_SHARED_DIR "/data/tum_rgbd_freiburg1_rpy_first10s/rgbd_dataset_freiburg1_rpy";
  if (!fs::exists(dataset + "/rgb.txt")) GTEST_SKIP() << "real TUM fr1/rpy not found at " << dataset;
  const nlohmann::json j = run(dataset, " --config " + shell_quoted(GEOFLOW_SOURCE_DIR "/configs/tum_rgbd.yaml"));
  EXPECT_EQ(j["maps"], 1);
  EXPECT_EQ(j["frames_with_pose"], 300);
  EXPECT_LE(j["frames_lost"].get<int>(), 1);  // frame 114 (motion blur) with seed 0
  // Loop closure is on in the config, with the build's default vocabulary: the camera turns
  // about one spot, so it keeps coming back (7 loops accepted, all within 10 cm and 22 deg of
  // their candidate in the ground truth); 4.1 cm without them, 2.7 cm with.
  EXPECT_TRUE(j["loop"]["active"].get<bool>());
  EXPECT_GE(j["loop"]["accepted"].get<int>(), 1);
  const geoflow::Trajectory truth = geoflow::read_tum_trajectory(dataset + "/groundtruth.txt");
  for (const nlohmann::json& loop : j["loop"]["closed"]) {
    const int64_t query = loop["query_t_ns"].get<int64_t>();
    const int64_t candidate = loop["candidate_t_ns"].get<int64_t>();
    const double apart_m = (nearest_pose(truth, query).translation() - nearest_pose(truth, candidate).translation()).norm();
    EXPECT_LT(apart_m, 0.25) << "loop " << query << " -> " << candidate << " is not a revisit";
  }
  EXPECT_LT(ate_se3(dataset + "/groundtruth.txt"), 0.035);  // 2.7 cm
}

}  // namespace
