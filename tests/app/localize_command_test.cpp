// Runs the real `geoflow run --save-map` and `geoflow localize` on a tiny rendered sequence: the
// localized trajectory agrees with the mapping run's in the map frame; a map of another
// calibration, a corrupt map file and a missing vocabulary fail with exit code 1 naming the file.
#include <gtest/gtest.h>

#include "cli_runner.h"
#include "tiny_dataset.h"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "io/trajectory.h"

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

using cli_test::shell_quoted;

class LocalizeCommandTest : public ::testing::Test {
 protected:
  // The tiny dataset (3 s stereo at 0.4 resolution, shared with the run command tests), its map
  // from `geoflow run --save-map` and a small vocabulary trained on its images, once per process.
  static void SetUpTestSuite() {
    dir_ = cli_test::make_scratch_dir("geoflow_loccmd_");
    dataset_ = new std::string(tiny_dataset());
    cli_test::save_map_and_train_vocabulary(*dataset_, path("run.txt"), path("room.map"), path("voc.bin"));
  }
  static void TearDownTestSuite() {
    cli_test::remove_scratch_dir(&dir_);
    delete dataset_;
  }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static std::string tiny_dataset() { return cli_test::tiny_room_stereo_dataset(); }
  static std::string localize_args(const std::string& map, const std::string& out) {
    return "localize --map " + shell_quoted(map) + " --dataset " + shell_quoted(*dataset_) + " --vocabulary " +
           shell_quoted(path("voc.bin")) + " --out " + shell_quoted(out) + " --quiet";
  }
  static fs::path* dir_;
  static std::string* dataset_;
};

fs::path* LocalizeCommandTest::dir_ = nullptr;
std::string* LocalizeCommandTest::dataset_ = nullptr;

TEST_F(LocalizeCommandTest, LocalizesTheMappedSequenceInTheMapFrame) {
  const Result r = geoflow(localize_args(path("room.map"), path("loc.txt")) + " --deterministic --stats " +
                           shell_quoted(path("loc.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("localize: "), std::string::npos) << r.output;
  const nlohmann::json stats = nlohmann::json::parse(read_file(path("loc.json")));
  EXPECT_TRUE(stats.at("relocalized").get<bool>());
  EXPECT_EQ(stats.at("first_relocalization_frame").get<int>(), 0);
  EXPECT_GT(stats.at("relocalization_success_rate").get<double>(), 0.0);
  EXPECT_EQ(stats.at("retrieval").get<std::string>(), "unified");
  EXPECT_GE(stats.at("relocalization_attempt_ms").at("count").get<int>(), 1);
  // The same frames, in the same map: every pose the mapping run gave agrees within 2 cm
  // without any alignment (the localized trajectory is in the map's frame).
  const geoflow::Trajectory mapped = geoflow::read_tum_trajectory(path("run.txt"));
  const geoflow::Trajectory localized = geoflow::read_tum_trajectory(path("loc.txt"));
  EXPECT_EQ(stats.at("frames_localized").get<std::size_t>(), localized.size());
  std::map<int64_t, geoflow::SE3> by_time;
  for (const geoflow::StampedPose& p : localized) by_time[p.t_ns] = p.T_w_b;
  std::size_t compared = 0;
  double sum_sq = 0.0, worst = 0.0;
  for (const geoflow::StampedPose& p : mapped) {
    const auto it = by_time.find(p.t_ns);
    if (it == by_time.end()) continue;
    ++compared;
    const double d = (it->second.translation() - p.T_w_b.translation()).norm();
    sum_sq += d * d;
    worst = std::max(worst, d);
  }
  ASSERT_GE(compared + 2, mapped.size());
  const double rms = std::sqrt(sum_sq / static_cast<double>(compared));
  std::printf("localized vs mapping run, map frame: rms %.4f m, max %.4f m over %zu poses\n", rms, worst, compared);
  EXPECT_LT(rms, 0.015);
  EXPECT_LT(worst, 0.05);
}

// No --vocabulary: the default vocabulary the build trained from Debian's photographs (never
// trained on this room) relocalizes the first frame and the poses agree with the mapping run's.
TEST_F(LocalizeCommandTest, LocalizesWithTheBuildsDefaultVocabularyWithoutAFlag) {
  if (!fs::exists(GEOFLOW_DEFAULT_VOCABULARY_FILE))
    GTEST_SKIP() << GEOFLOW_DEFAULT_VOCABULARY_FILE << " is absent: the build could not make it";
  const Result r = geoflow("localize --map " + shell_quoted(path("room.map")) + " --dataset " + shell_quoted(*dataset_) +
                           " --out " + shell_quoted(path("dloc.txt")) + " --quiet --deterministic --stats " +
                           shell_quoted(path("dloc.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The mapping run used the default vocabulary, so its map refers to it by checksum.
  EXPECT_NE(r.output.find(std::string("localize: the default vocabulary ") + GEOFLOW_DEFAULT_VOCABULARY_FILE +
                          " (the map refers to it by checksum"),
            std::string::npos)
      << r.output;
  const nlohmann::json stats = nlohmann::json::parse(read_file(path("dloc.json")));
  EXPECT_TRUE(stats.at("relocalized").get<bool>());
  EXPECT_EQ(stats.at("first_relocalization_frame").get<int>(), 0);
  const geoflow::Trajectory mapped = geoflow::read_tum_trajectory(path("run.txt"));
  const geoflow::Trajectory localized = geoflow::read_tum_trajectory(path("dloc.txt"));
  std::map<int64_t, geoflow::SE3> by_time;
  for (const geoflow::StampedPose& p : localized) by_time[p.t_ns] = p.T_w_b;
  std::size_t compared = 0;
  double sum_sq = 0.0;
  for (const geoflow::StampedPose& p : mapped) {
    const auto it = by_time.find(p.t_ns);
    if (it == by_time.end()) continue;
    ++compared;
    sum_sq += (it->second.translation() - p.T_w_b.translation()).squaredNorm();
  }
  ASSERT_GE(compared + 2, mapped.size());
  const double rms = std::sqrt(sum_sq / static_cast<double>(compared));
  std::printf("default vocabulary: localized vs mapping run, map frame: rms %.4f m over %zu poses\n", rms, compared);
  EXPECT_LT(rms, 0.015);
}

TEST_F(LocalizeCommandTest, DeterministicRunsAreIdenticalAndScoreInTheMapFrame) {
  const std::string score =
      " --map-trajectory " + shell_quoted(path("run.txt")) + " --map-dataset " + shell_quoted(*dataset_);
  const Result a = geoflow(localize_args(path("room.map"), path("det_a.txt")) + " --deterministic --stats " +
                           shell_quoted(path("det_a.json")) + score);
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const Result b = geoflow(localize_args(path("room.map"), path("det_b.txt")) + " --deterministic");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_FALSE(read_file(path("det_a.txt")).empty());
  EXPECT_EQ(read_file(path("det_a.txt")), read_file(path("det_b.txt")));
  // The same dataset as the map's: its own alignment puts the localized poses on the ground truth.
  EXPECT_NE(a.output.find("in the map frame"), std::string::npos) << a.output;
  const nlohmann::json stats = nlohmann::json::parse(read_file(path("det_a.json")));
  EXPECT_LT(stats.at("ate_map_frame_rmse_m").get<double>(), 0.02);
  EXPECT_LT(stats.at("map_alignment_ate_se3_rmse_m").get<double>(), 0.02);
  // Only one of the pair: a usage error.
  const Result c = geoflow(localize_args(path("room.map"), path("det_c.txt")) + " --map-trajectory " +
                           shell_quoted(path("run.txt")));
  EXPECT_EQ(c.exit_code, 1) << c.output;
  EXPECT_NE(c.output.find("go together"), std::string::npos) << c.output;
}

TEST_F(LocalizeCommandTest, MapOfAnotherCalibrationFailsNamingTheFile) {
  // The dataset's calibration with cam0's focal length changed: load_map's fingerprint check.
  std::string camchain = read_file(fs::path(*dataset_) / "camchain.yaml");
  const std::size_t at = camchain.find("intrinsics: [");
  ASSERT_NE(at, std::string::npos);
  // fx 10 % larger (a plausible calibration, only not the map's).
  const std::size_t fx_end = camchain.find(',', at + 13);
  const double fx = std::stod(camchain.substr(at + 13, fx_end - (at + 13)));
  camchain.replace(at + 13, fx_end - (at + 13), std::to_string(1.1 * fx));
  std::ofstream(path("other_camchain.yaml")) << camchain;
  const Result r = geoflow(localize_args(path("room.map"), path("wrong.txt")) + " --calib " +
                           shell_quoted(path("other_camchain.yaml")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("room.map")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("different calibration"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("wrong.txt")));
}

TEST_F(LocalizeCommandTest, CorruptMapFileFailsNamingTheFile) {
  // Not a map at all, and a real map with flipped bytes in the middle.
  std::ofstream(path("garbage.map")) << "this is not a geoflow map\n";
  Result r = geoflow(localize_args(path("garbage.map"), path("g.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("garbage.map")), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("g.txt")));

  std::string bytes = read_file(path("room.map"));
  ASSERT_GT(bytes.size(), 1000u);
  for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 16; ++i) bytes[i] = static_cast<char>(~bytes[i]);
  std::ofstream(path("flipped.map"), std::ios::binary) << bytes;
  r = geoflow(localize_args(path("flipped.map"), path("f.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("flipped.map")), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("f.txt")));
}

TEST_F(LocalizeCommandTest, MissingVocabularyOrMapFails) {
  Result r = geoflow("localize --map " + shell_quoted(path("room.map")) + " --dataset " + shell_quoted(*dataset_) +
                     " --vocabulary " + shell_quoted(path("no_vocabulary.bin")) + " --out " + shell_quoted(path("v.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no_vocabulary.bin"), std::string::npos) << r.output;
  r = geoflow(localize_args(path("no.map"), path("m.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no.map"), std::string::npos) << r.output;
  // --retrieval takes the two modes only (CLI11 rejects others).
  r = geoflow(localize_args(path("room.map"), path("m.txt")) + " --retrieval best");
  EXPECT_NE(r.exit_code, 0) << r.output;
}

TEST_F(LocalizeCommandTest, ReferenceCameraRetrievalRunsToo) {
  const Result r = geoflow(localize_args(path("room.map"), path("ref.txt")) + " --retrieval reference_camera --stats " +
                           shell_quoted(path("ref.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json stats = nlohmann::json::parse(read_file(path("ref.json")));
  EXPECT_EQ(stats.at("retrieval").get<std::string>(), "reference-camera");
  EXPECT_TRUE(stats.at("relocalized").get<bool>());
}

}  // namespace

namespace {

// Maps carry their vocabulary (issue 14): a map built with a vocabulary the build does not have
// stores it whole, and localize needs no flag for it; a map saved without one makes localize
// ask for --vocabulary, naming the map.
TEST_F(LocalizeCommandTest, AMapCarriesItsOwnVocabularyAndOneWithoutAsksForIt) {
  const std::string run = "run --dataset " + shell_quoted(*dataset_) + " --deterministic --quiet --max-frames 40";
  Result r = geoflow(run + " --vocabulary " + shell_quoted(path("voc.bin")) + " --out " + shell_quoted(path("e.txt")) +
                     " --save-map " + shell_quoted(path("embedded.map")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = geoflow("localize --map " + shell_quoted(path("embedded.map")) + " --dataset " + shell_quoted(*dataset_) +
              " --out " + shell_quoted(path("eloc.txt")) + " --quiet --deterministic --stats " +
              shell_quoted(path("eloc.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("localize: the vocabulary " + path("embedded.map") + " carries (an embedded vocabulary"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(nlohmann::json::parse(read_file(path("eloc.json"))).at("relocalized").get<bool>());
  // The embedded vocabulary is the one given at mapping time: the map is larger by about its size.
  EXPECT_GT(fs::file_size(path("embedded.map")), fs::file_size(path("voc.bin")));

  r = geoflow(run + " --vocabulary none --out " + shell_quoted(path("n.txt")) + " --save-map " +
              shell_quoted(path("bare.map")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = geoflow("localize --map " + shell_quoted(path("bare.map")) + " --dataset " + shell_quoted(*dataset_) +
              " --out " + shell_quoted(path("nloc.txt")) + " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("bare.map") + ": the map carries no vocabulary"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--vocabulary FILE"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("nloc.txt")));
  // With the flag it localizes.
  r = geoflow(localize_args(path("bare.map"), path("nloc.txt")));
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace
