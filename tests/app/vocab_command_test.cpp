// Runs the real `geoflow vocab train | info | convert` on simulator images and on bad input.
#include <gtest/gtest.h>

#include "cli_runner.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {
namespace fs = std::filesystem;

using CliRun = cli_test::CliResult;
CliRun geoflow(const std::string& args) { return cli_test::run_geoflow(args); }

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class VocabCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("geoflow_vocab_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Half a second of room-mono at half resolution: 11 images of a textured room.
  fs::path images() {
    const fs::path seq = dir_ / "seq";
    const CliRun r = geoflow("simulate --preset room-mono --seconds 0.5 --image-scale 0.5 --out '" + seq.string() + "'");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return seq;
  }
  fs::path dir_;
};

TEST_F(VocabCommandTest, TrainInfoConvertRoundTrip) {
  const fs::path seq = images();
  const fs::path bin = dir_ / "v.bin", txt = dir_ / "v.txt", back = dir_ / "back.bin";
  CliRun r = geoflow("vocab train --images '" + seq.string() + "' --out '" + bin.string() + "' --k 4 --levels 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(bin));

  r = geoflow("vocab info '" + bin.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("k, L:       4, 3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("words:      64"), std::string::npos) << r.output;  // 4^3 leaves

  // Binary -> ORBvoc.txt layout (header "k L scoring weighting") -> binary: the same bytes.
  r = geoflow("vocab convert '" + bin.string() + "' '" + txt.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream text(txt);
  std::string header;
  std::getline(text, header);
  EXPECT_EQ(header.rfind("4 3 ", 0), 0u) << header;
  r = geoflow("vocab convert '" + txt.string() + "' '" + back.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(bytes_of(bin), bytes_of(back));
}

TEST_F(VocabCommandTest, BadInputFailsNamingTheFile) {
  const fs::path missing = dir_ / "no_such_folder";
  CliRun r = geoflow("vocab train --images '" + missing.string() + "' --out '" + (dir_ / "x.bin").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(missing.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.bin"));

  const fs::path garbage = dir_ / "garbage.txt";
  std::ofstream(garbage) << "this is not a vocabulary\n";
  r = geoflow("vocab info '" + garbage.string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(garbage.string() + ":1"), std::string::npos) << r.output;

  r = geoflow("vocab info '" + (dir_ / "absent.voc").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("absent.voc"), std::string::npos) << r.output;
}

}  // namespace
