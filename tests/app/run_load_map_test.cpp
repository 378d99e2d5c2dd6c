// `geoflow run --load-map` on a tiny rendered room (3 s stereo at 0.4 resolution): the recording
// played again continues its saved map (relocalized at its first frame, trajectory in the map's
// frame, the extended map saved and continued once more); a missing, corrupt or
// other-calibration map and a missing vocabulary fail with exit code 1 naming the file. (Its
// --session2 recording sees too little of session 1's 3 s for a relocalization; the System
// tests run real second sessions.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_runner.h"
#include "tiny_dataset.h"
#include "io/trajectory.h"

namespace {

namespace fs = std::filesystem;

using Result = cli_test::CliResult;
Result geoflow(const std::string& args) { return cli_test::run_geoflow(args); }

using cli_test::shell_quoted;

using cli_test::read_file;

class RunLoadMapTest : public ::testing::Test {
 protected:
  // Session 1's map and a small vocabulary trained on its images, once per process.
  static void SetUpTestSuite() {
    dir_ = cli_test::make_scratch_dir("geoflow_loadmap_");
    session1_ = new std::string(cli_test::tiny_room_stereo_dataset());
    cli_test::save_map_and_train_vocabulary(*session1_, path("s1.txt"), path("s1.map"), path("voc.bin"));
  }
  static void TearDownTestSuite() {
    cli_test::remove_scratch_dir(&dir_);
    delete session1_;
  }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static std::string continue_args(const std::string& map, const std::string& out) {
    return "run --dataset " + shell_quoted(*session1_) + " --load-map " + shell_quoted(map) + " --vocabulary " +
           shell_quoted(path("voc.bin")) + " --deterministic --quiet --out " + shell_quoted(out);
  }
  static fs::path* dir_;
  static std::string* session1_;
};

fs::path* RunLoadMapTest::dir_ = nullptr;
std::string* RunLoadMapTest::session1_ = nullptr;

TEST_F(RunLoadMapTest, ASecondRunContinuesTheMapAndTheExtendedMapLoadsAgain) {
  const Result r = geoflow(continue_args(path("s1.map"), path("s2.txt")) + " --stats " + shell_quoted(path("s2.json")) +
                           " --save-map " + shell_quoted(path("s12.map")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("continuing map " + path("s1.map")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sessions: relocalized into the loaded map"), std::string::npos) << r.output;
  const nlohmann::json stats = nlohmann::json::parse(read_file(path("s2.json")));
  const nlohmann::json& s = stats.at("sessions");
  EXPECT_TRUE(s.at("loaded_map").get<bool>());
  EXPECT_TRUE(s.at("relocalized_into_loaded_map").get<bool>());
  EXPECT_LT(s.at("first_relocalization_s").get<double>(), 1.0);
  EXPECT_GE(s.at("relocalization_ms").at("count").get<int>(), 1);
  EXPECT_EQ(stats.at("maps").get<int>(), 1);
  // The same frames in the same map frame: the poses agree with the first run's, no alignment.
  std::map<int64_t, geoflow::SE3> first;
  for (const geoflow::StampedPose& p : geoflow::read_tum_trajectory(path("s1.txt"))) first[p.t_ns] = p.T_w_b;
  double sum_sq = 0.0;
  std::size_t compared = 0;
  for (const geoflow::StampedPose& p : geoflow::read_tum_trajectory(path("s2.txt"))) {
    const auto it = first.find(p.t_ns);
    if (it == first.end()) continue;
    sum_sq += (it->second.translation() - p.T_w_b.translation()).squaredNorm();
    ++compared;
  }
  ASSERT_GT(compared, first.size() / 2);
  const double rms = std::sqrt(sum_sq / static_cast<double>(compared));
  std::printf("continued run vs first run, map frame: rms %.4f m over %zu poses\n", rms, compared);
  EXPECT_LT(rms, 0.02);
  // The extended map holds more keyframes than session 1's, and a third run continues it.
  EXPECT_GT(stats.at("keyframes").get<std::size_t>(), s.at("loaded_keyframes").get<std::size_t>());
  ASSERT_TRUE(fs::exists(path("s12.map")));
  const Result again = geoflow(continue_args(path("s12.map"), path("s3.txt")) + " --stats " + shell_quoted(path("s3.json")));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const nlohmann::json third = nlohmann::json::parse(read_file(path("s3.json")));
  EXPECT_EQ(third.at("sessions").at("loaded_keyframes").get<std::size_t>(), stats.at("keyframes").get<std::size_t>());
  EXPECT_TRUE(third.at("sessions").at("relocalized_into_loaded_map").get<bool>());
}

TEST_F(RunLoadMapTest, MissingOrCorruptMapFailsNamingTheFile) {
  Result r = geoflow(continue_args(path("no.map"), path("a.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("no.map")), std::string::npos) << r.output;
  std::ofstream(path("garbage.map")) << "this is not a geoflow map\n";
  r = geoflow(continue_args(path("garbage.map"), path("b.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("garbage.map")), std::string::npos) << r.output;
  std::string bytes = read_file(path("s1.map"));
  ASSERT_GT(bytes.size(), 1000u);
  for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 16; ++i) bytes[i] = static_cast<char>(~bytes[i]);
  std::ofstream(path("flipped.map"), std::ios::binary) << bytes;
  r = geoflow(continue_args(path("flipped.map"), path("c.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("flipped.map")), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("a.txt")) || fs::exists(path("b.txt")) || fs::exists(path("c.txt")));
}

TEST_F(RunLoadMapTest, MapOfAnotherCalibrationFailsNamingTheFile) {
  std::string camchain = read_file(fs::path(*session1_) / "camchain.yaml");
  const std::size_t at = camchain.find("intrinsics: [");
  ASSERT_NE(at, std::string::npos);
  // fx 10 % larger (a plausible calibration, only not the map's).
  const std::size_t fx_end = camchain.find(',', at + 13);
  const double fx = std::stod(camchain.substr(at + 13, fx_end - (at + 13)));
  camchain.replace(at + 13, fx_end - (at + 13), std::to_string(1.1 * fx));
  std::ofstream(path("other_camchain.yaml")) << camchain;
  const Result r = geoflow(continue_args(path("s1.map"), path("d.txt")) + " --calib " + shell_quoted(path("other_camchain.yaml")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("s1.map")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("different calibration"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("d.txt")));
}

TEST_F(RunLoadMapTest, WithoutAVocabularyFailsNamingTheMap) {
  const Result r = geoflow("run --dataset " + shell_quoted(*session1_) + " --load-map " + shell_quoted(path("s1.map")) +
                           " --vocabulary none --quiet --out " + shell_quoted(path("e.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("s1.map")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("needs a vocabulary"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--vocabulary none"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("e.txt")));
}

}  // namespace
