// detect_format: which reader a dataset folder gets when neither --format nor the config says.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "app/dataset_setup.h"
#include "common/error.h"

namespace {

namespace fs = std::filesystem;

class DetectFormatTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("geoflow_detect_") + info->name() + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void touch(const std::string& name) { std::ofstream(dir_ / name) << "\n"; }
  fs::path dir_;
};

TEST_F(DetectFormatTest, KittiSequenceNeedsCalibTimesAndImage0) {
  touch("calib.txt");
  EXPECT_THROW(geoflow::detect_format(dir_.string()), geoflow::InputError);
  touch("times.txt");
  EXPECT_THROW(geoflow::detect_format(dir_.string()), geoflow::InputError);
  fs::create_directories(dir_ / "image_0");
  EXPECT_EQ(geoflow::detect_format(dir_.string()), "kitti");
}

TEST_F(DetectFormatTest, EurocAndTumStillWin) {
  touch("rgb.txt");
  EXPECT_EQ(geoflow::detect_format(dir_.string()), "tum");
  fs::create_directories(dir_ / "mav0");
  EXPECT_EQ(geoflow::detect_format(dir_.string()), "euroc");
}

TEST_F(DetectFormatTest, UnknownFolderNamesTheKnownLayouts) {
  try {
    geoflow::detect_format(dir_.string());
    FAIL() << "expected InputError";
  } catch (const geoflow::InputError& e) {
    EXPECT_EQ(e.file(), dir_.string());
    EXPECT_NE(e.message().find("calib.txt + times.txt + image_0/"), std::string::npos) << e.what();
  }
}

TEST(DetectFormat, RealKittiPiece) {
  const std::string sequence = GEOFLOW_SHARED_DIR "/data/kitti_odometry_piece/sequences/90";
  if (!fs::exists(sequence + "/calib.txt")) GTEST_SKIP() << "real KITTI odometry piece not found at " << sequence;
  EXPECT_EQ(geoflow::detect_format(sequence), "kitti");
}

}  // namespace
