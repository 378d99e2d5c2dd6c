// The vocabulary lookup (--vocabulary > loop.vocabulary > the build's default; "none"), the
// default vocabulary the build trained from Debian's photographs, and what `vocab train` reads
// (image lists, --max-size).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "app/default_vocabulary.h"
#include "app/training_images.h"
#include "cli_runner.h"
#include "common/error.h"
#include "features/orb/vocabulary_io.h"
#include "tiny_dataset.h"

namespace {
namespace fs = std::filesystem;
using geoflow::app::choose_vocabulary;
using geoflow::app::default_vocabulary_beside;
using geoflow::app::VocabularyChoice;

class VocabularyLookupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("geoflow_default_voc_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(ChooseVocabulary, FlagThenConfigThenDefault) {
  EXPECT_EQ(choose_vocabulary("f.voc", "c.voc", "d.voc").path, "f.voc");
  EXPECT_EQ(choose_vocabulary("", "c.voc", "d.voc").path, "c.voc");
  const VocabularyChoice d = choose_vocabulary("", "", "d.voc");
  EXPECT_EQ(d.path, "d.voc");
  EXPECT_NE(d.reason.find("default"), std::string::npos) << d.reason;
  EXPECT_NE(choose_vocabulary("f.voc", "", "").reason.find("--vocabulary"), std::string::npos);
  EXPECT_NE(choose_vocabulary("", "c.voc", "").reason.find("loop.vocabulary"), std::string::npos);
}

TEST(ChooseVocabulary, NoneOrNothingGivesNoVocabulary) {
  // "none" stops the search: neither the config's file nor the default is used.
  EXPECT_EQ(choose_vocabulary("none", "c.voc", "d.voc").path, "");
  EXPECT_EQ(choose_vocabulary("", "none", "d.voc").path, "");
  // ... but a flag still overrides the config's "none".
  EXPECT_EQ(choose_vocabulary("f.voc", "none", "d.voc").path, "f.voc");
  // No default beside the program: today's behaviour (no vocabulary), with a reason that says so.
  const VocabularyChoice missing = choose_vocabulary("", "", "");
  EXPECT_EQ(missing.path, "");
  EXPECT_NE(missing.reason.find("no default vocabulary"), std::string::npos) << missing.reason;
}

TEST_F(VocabularyLookupTest, DefaultVocabularyIsFoundBesideTheProgram) {
  // <prefix>/bin/geoflow and <prefix>/share/geoflow/orb_default.gfvoc: build tree and install.
  fs::create_directories(dir_ / "bin");
  std::ofstream(dir_ / "bin" / "geoflow") << "";
  EXPECT_EQ(default_vocabulary_beside((dir_ / "bin" / "geoflow").string()), "");
  fs::create_directories(dir_ / "share" / "geoflow");
  std::ofstream(dir_ / "share" / "geoflow" / "orb_default.gfvoc") << "x";
  EXPECT_EQ(default_vocabulary_beside((dir_ / "bin" / "geoflow").string()),
            (dir_ / "share" / "geoflow" / "orb_default.gfvoc").string());
  // A folder of that name is not a vocabulary.
  fs::remove(dir_ / "share" / "geoflow" / "orb_default.gfvoc");
  fs::create_directories(dir_ / "share" / "geoflow" / "orb_default.gfvoc");
  EXPECT_EQ(default_vocabulary_beside((dir_ / "bin" / "geoflow").string()), "");
}

TEST(BuildDefaultVocabulary, LoadsWithTheBuildsParametersAndFewStopWords) {
  const std::string file = GEOFLOW_DEFAULT_VOCABULARY_FILE;
  if (!fs::exists(file))
    GTEST_SKIP() << file << " is absent: the build could not make it (GEOFLOW_DEFAULT_VOCABULARY OFF, or the "
                 << "photos could not be fetched; see build/vocabulary-photos/fetch.log)";
  EXPECT_EQ(default_vocabulary_beside(GEOFLOW_BIN), file);
  const geoflow::Vocabulary voc = geoflow::load_vocabulary(file);
  EXPECT_EQ(voc.branching(), GEOFLOW_VOCABULARY_K);
  EXPECT_EQ(voc.levels(), GEOFLOW_VOCABULARY_LEVELS);
  std::size_t full = 1;
  for (int l = 0; l < voc.levels(); ++l) full *= static_cast<std::size_t>(voc.branching());
  // ~110k descriptors into k^L = 100k leaves: most branches are full, some end early.
  EXPECT_GT(voc.num_words(), full / 4);
  EXPECT_LE(voc.num_words(), full);
  std::size_t stop_words = 0;
  for (uint32_t w = 0; w < voc.num_words(); ++w) stop_words += voc.word_weight(w) == 0.0 ? 1 : 0;
  EXPECT_LT(stop_words, voc.num_words() / 100) << stop_words << " of " << voc.num_words() << " words have idf 0";

  // `vocab info` with no argument finds it and says why.
  const cli_test::CliResult r = cli_test::run_geoflow("vocab info");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("the default one the build trained"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("k, L:       " + std::to_string(GEOFLOW_VOCABULARY_K) + ", " +
                          std::to_string(GEOFLOW_VOCABULARY_LEVELS)),
            std::string::npos)
      << r.output;
}

TEST_F(VocabularyLookupTest, RunLogSaysWhichVocabularyAndWhy) {
  const std::string dataset = cli_test::tiny_room_stereo_dataset();
  const std::string base = "run --dataset " + cli_test::shell_quoted(dataset) + " --deterministic --quiet --max-frames 3 --out " +
                           cli_test::shell_quoted((dir_ / "t.txt").string());
  cli_test::CliResult r = cli_test::run_geoflow(base + " --vocabulary none");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("run: no vocabulary (--vocabulary none)"), std::string::npos) << r.output;
  r = cli_test::run_geoflow(base);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  if (fs::exists(GEOFLOW_DEFAULT_VOCABULARY_FILE)) {
    EXPECT_NE(r.output.find(std::string("run: vocabulary ") + GEOFLOW_DEFAULT_VOCABULARY_FILE), std::string::npos) << r.output;
  } else {
    EXPECT_NE(r.output.find("run: no vocabulary: no --vocabulary"), std::string::npos) << r.output;
  }
  // A named file that does not exist is an error naming it, not a silent fallback to the default.
  r = cli_test::run_geoflow(base + " --vocabulary " + cli_test::shell_quoted((dir_ / "absent.voc").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("absent.voc"), std::string::npos) << r.output;
  // localize cannot do without one: "none" is an error that says so (before the map is read).
  r = cli_test::run_geoflow("localize --map " + cli_test::shell_quoted((dir_ / "m.map").string()) + " --dataset " +
                            cli_test::shell_quoted(dataset) + " --vocabulary none --out " +
                            cli_test::shell_quoted((dir_ / "l.txt").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("localize needs a vocabulary"), std::string::npos) << r.output;
}

TEST_F(VocabularyLookupTest, ImageListReadsRelativePathsAndNamesABadLine) {
  std::ofstream(dir_ / "a.png") << "x";
  fs::create_directories(dir_ / "sub");
  std::ofstream(dir_ / "sub" / "b.png") << "x";
  std::ofstream(dir_ / "list.txt") << "# photos\n\n  a.png  \n" << (dir_ / "sub" / "b.png").string() << "\n";
  const std::vector<std::string> files = geoflow::app::read_image_list((dir_ / "list.txt").string());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0], (dir_ / "a.png").string());
  EXPECT_EQ(files[1], (dir_ / "sub" / "b.png").string());

  std::ofstream(dir_ / "bad.txt") << "a.png\n# fine\nmissing.png\n";
  try {
    geoflow::app::read_image_list((dir_ / "bad.txt").string());
    FAIL() << "a missing image was accepted";
  } catch (const geoflow::InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "empty.txt") << "# nothing\n";
  EXPECT_THROW(geoflow::app::read_image_list((dir_ / "empty.txt").string()), geoflow::InputError);
  EXPECT_THROW(geoflow::app::read_image_list((dir_ / "absent.txt").string()), geoflow::InputError);
}

TEST(DownscaleToMaxSide, ShrinksTheLongSideOnlyAndAverages) {
  cv::Mat wide(600, 1600, CV_8UC1);
  // Alternating columns 0/200: INTER_AREA averages them to ~100, nearest-neighbour would not.
  for (int c = 0; c < wide.cols; ++c) wide.col(c).setTo(c % 2 == 0 ? 0 : 200);
  const cv::Mat small = geoflow::app::downscale_to_max_side(wide, 800);
  EXPECT_EQ(small.cols, 800);
  EXPECT_EQ(small.rows, 300);
  EXPECT_NEAR(cv::mean(small)[0], 100.0, 1.0);
  EXPECT_NEAR(small.at<uint8_t>(150, 400), 100, 1);
  const cv::Mat tall(1000, 10, CV_8UC1, cv::Scalar(7));
  const cv::Mat tall_small = geoflow::app::downscale_to_max_side(tall, 100);
  EXPECT_EQ(tall_small.rows, 100);
  EXPECT_EQ(tall_small.cols, 1);
  EXPECT_EQ(geoflow::app::downscale_to_max_side(wide, 2000).cols, 1600);  // never enlarges
  EXPECT_EQ(geoflow::app::downscale_to_max_side(wide, 0).cols, 1600);     // 0: no limit
}

TEST_F(VocabularyLookupTest, VocabTrainFromAListWithMaxSize) {
  // Two 640x480 noise images: at --max-size 160 ORB finds far fewer corners than at full size.
  cv::RNG rng(7);
  for (const char* name : {"n1.png", "n2.png"}) {
    cv::Mat noise(480, 640, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::imwrite((dir_ / name).string(), noise);
  }
  std::ofstream(dir_ / "list.txt") << "n1.png\nn2.png\n";
  const auto train = [&](const std::string& extra) {
    return cli_test::run_geoflow("vocab train --image-list " + cli_test::shell_quoted((dir_ / "list.txt").string()) +
                                 " --out " + cli_test::shell_quoted((dir_ / "v.bin").string()) +
                                 " --k 3 --levels 2 --threads 1 " + extra);
  };
  cli_test::CliResult full = train("");
  ASSERT_EQ(full.exit_code, 0) << full.output;
  EXPECT_NE(full.output.find("from 0.6 Mpx"), std::string::npos) << full.output;  // 2 x 0.31 Mpx
  cli_test::CliResult small = train("--max-size 160");
  ASSERT_EQ(small.exit_code, 0) << small.output;
  EXPECT_NE(small.output.find("long side at most 160 px"), std::string::npos) << small.output;
  EXPECT_NE(small.output.find("from 0.0 Mpx"), std::string::npos) << small.output;  // 2 x 160x120
  EXPECT_EQ(train("--max-size -1").exit_code, 1);
}

}  // namespace
