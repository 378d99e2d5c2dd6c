// Accuracy on the real recordings of ../shared/data (skipped where they are absent): the whole
// `geoflow run` as a user starts it, scored by the run's own ground-truth comparison.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_runner.h"
#include "io/trajectory.h"

namespace {

namespace fs = std::filesystem;
using cli_test::run_geoflow;
using cli_test::shell_quoted;

// A copy of a TUM RGB-D folder (links to the published files) whose RGB and depth frames from
// `from_s` to `to_s` after the first RGB frame are black and zero: a lens covered for a while, so
// the run must lose track, then find its own map again when the images come back.
void write_covered_copy(const fs::path& source, double from_s, double to_s, const fs::path& copy) {
  struct Stream {
    const char* list;
    const char* folder;
    cv::Mat covered;  // what a covered frame holds
  };
  const Stream streams[] = {{"rgb.txt", "rgb", cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0))},
                            {"depth.txt", "depth", cv::Mat(480, 640, CV_16UC1, cv::Scalar::all(0))}};
  fs::create_directories(copy);
  fs::create_symlink(source / "groundtruth.txt", copy / "groundtruth.txt");
  double first = -1.0;
  for (const Stream& stream : streams) {  // rgb.txt first: its first stamp is the origin
    fs::create_directories(copy / stream.folder);
    fs::copy_file(source / stream.list, copy / stream.list);
    std::ifstream in(source / stream.list);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      double t = 0.0;
      std::string file;
      fields >> t >> file;
      if (first < 0.0) first = t;
      if (t - first >= from_s && t - first <= to_s) {
        cv::imwrite((copy / file).string(), stream.covered);
      } else {
        fs::create_symlink(source / file, copy / file);
      }
    }
  }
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
  // 1.39 m over 52 m (1.12 m before tracks short of map points re-attached the local map, whose
  // far points pull the scale to 0.91 from 0.93 while the shape improved: 7-DoF 0.28 from
  // 0.31 m; realtime runs score 1.28-1.49 m either way); most of it is scale: this piece's stereo
  // calibration and ground truth disagree by 4-6 % (docs/results.md), so a perfect stereo system
  // would score ~0.6 m 6-DoF here.
  EXPECT_LT(j["ate_se3_rmse_m"].get<double>(), 1.5);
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
    geoflow::SE3 at_query, at_candidate;  // TUM's motion capture runs at 100 Hz
    ASSERT_TRUE(geoflow::interpolate_pose(truth, query, 20'000'000, &at_query));
    ASSERT_TRUE(geoflow::interpolate_pose(truth, candidate, 20'000'000, &at_candidate));
    const double apart_m = (at_query.translation() - at_candidate.translation()).norm();
    EXPECT_LT(apart_m, 0.25) << "loop " << query << " -> " << candidate << " is not a revisit";
  }
  EXPECT_LT(ate_se3(dataset + "/groundtruth.txt"), 0.035);  // 2.7 cm
}

// The lens covered for 1.5 s, 5 s in (45 frames; the camera has turned through most of what it
// will see and goes on turning meanwhile): tracking is lost, and when the images come back the run
// relocalizes into its own map instead of starting a new one. Measured with the cover at 2.0, 3.5,
// 5.0 and 6.5 s: 1 loss, 1 map and 1-2 relocalizations each; ATE 6.0, 24.7, 3.9 and 4.0 cm, the
// 24.7 from the constant-velocity guesses while covered (marked coasted; no gyroscope in TUM),
// up to 1 m off during a fast turn. Covered for 0.5 s the tracker re-attaches its local map from
// the last pose and needs no relocalization in 3 of the 4.
TEST_F(RealRecordingsTest, TumFr1RpyRelocalizesIntoItsOwnMapAfterTheLensWasCovered) {
  const fs::path dataset = GEOFLOW_SHARED_DIR "/data/tum_rgbd_freiburg1_rpy_first10s/rgbd_dataset_freiburg1_rpy";
  if (!fs::exists(dataset / "rgb.txt")) GTEST_SKIP() << "real TUM fr1/rpy not found at " << dataset;
  const fs::path covered = dir_ / dataset.filename();  // the name says fr1: its intrinsics
  write_covered_copy(dataset, 5.0, 6.5, covered);
  const nlohmann::json j = run(covered.string(), " --config " + shell_quoted(GEOFLOW_SOURCE_DIR "/configs/tum_rgbd.yaml"));
  std::printf("losses %d, maps %d, relocalizations %d of %d, merges %d, %d of %d frames with a pose\n",
              j["tracking_losses"].get<int>(), j["maps"].get<int>(),
              j["sessions"]["relocalization_successes"].get<int>(), j["sessions"]["relocalization_attempts"].get<int>(),
              j["sessions"]["merges"].get<int>(), j["frames_with_pose"].get<int>(), j["frames"].get<int>());
  EXPECT_GE(j["tracking_losses"].get<int>(), 1);
  EXPECT_EQ(j["maps"], 1);
  EXPECT_GE(j["sessions"]["relocalization_successes"].get<int>(), 1);
  EXPECT_LT(ate_se3((dataset / "groundtruth.txt").string()), 0.06);  // 3.9 cm
}

}  // namespace

