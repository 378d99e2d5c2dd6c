// `geoflow vocab recall` on the tiny rendered room (3 s stereo, its map from geoflow run
// --save-map): one row per variant over the same queries, the adapted and re-weighted ones
// retrained at the doubling counts; bad variants and a missing ground truth fail naming them.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>

#include "cli_runner.h"
#include "tiny_dataset.h"

namespace {

namespace fs = std::filesystem;
using cli_test::shell_quoted;

class VocabRecallCommandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = cli_test::make_scratch_dir("geoflow_recallcmd_");
    dataset_ = new std::string(cli_test::tiny_room_stereo_dataset());
    cli_test::save_map_and_train_vocabulary(*dataset_, path("run.txt"), path("room.map"), path("voc.bin"));
  }
  static void TearDownTestSuite() {
    cli_test::remove_scratch_dir(&dir_);
    delete dataset_;
  }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static std::string recall(const std::string& extra) {
    return "vocab recall --map " + shell_quoted(path("room.map")) + " --dataset " + shell_quoted(*dataset_) +
           " --vocabulary " + shell_quoted(path("voc.bin")) + " " + extra;
  }
  static fs::path* dir_;
  static std::string* dataset_;
};
fs::path* VocabRecallCommandTest::dir_ = nullptr;
std::string* VocabRecallCommandTest::dataset_ = nullptr;

TEST_F(VocabRecallCommandTest, ReportsEveryVariantOverTheSameQueries) {
  const cli_test::CliResult r =
      cli_test::run_geoflow(recall("--ground-truth map --exclude-recent 0.5 --min-keyframes 4"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::smatch m;
  std::string queries;
  for (const char* variant : {"fixed", "adapted", "reweighted"}) {
    ASSERT_TRUE(std::regex_search(r.output, m, std::regex(std::string("\n") + variant + " +([0-9]+) +([0-9]+) ")))
        << variant << "\n" << r.output;
    if (queries.empty()) queries = m[1];
    EXPECT_EQ(m[1], queries) << variant;
    EXPECT_GT(std::stoi(m[1]), 0);
  }
  // Trained at 4 keyframes, never on the query itself.
  EXPECT_NE(r.output.find("retrain at 4 keyframes"), std::string::npos) << r.output;
}

TEST_F(VocabRecallCommandTest, BadVariantOrMissingGroundTruthFailsNamingIt) {
  cli_test::CliResult r = cli_test::run_geoflow(recall("--variants fixed,bogus"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("'bogus'"), std::string::npos) << r.output;
  r = cli_test::run_geoflow(recall("--ground-truth " + shell_quoted(path("no_such_truth.txt"))));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(path("no_such_truth.txt")), std::string::npos) << r.output;
}

}  // namespace
