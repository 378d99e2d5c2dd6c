// Issue 13 (hostile input), defect 10: the map loader checked a file's structure and checksums
// but not its values. Each case saves a map with one bad value (save_map writes what it is
// given, as a re-signed file would hold it) and expects load_map to refuse it naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "map/binary_stream.h"
#include "map/map_io.h"
#include "map/map_io_records.h"
#include "map/small_valid_map.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

Rig one_camera_rig(double fx = 458.654) {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 752, 480, {fx, 457.296, 367.215, 248.375}, {}), SE3()});
  return rig;
}

class HostileMap : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("geoflow_hostile_map_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // The message load_map gives for the small map after `spoil` (empty when it loads).
  std::string load_error(const std::function<void(Map&)>& spoil) {
    const Rig rig = one_camera_rig();
    std::unique_ptr<Map> map = test::small_valid_map(rig);
    spoil(*map);
    const std::string file = path("spoiled.map");
    save_map(file, *map, rig);
    try {
      load_map(file, rig);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      return e.what();
    }
    return "";
  }
  KeyFrameCamera& camera(Map& map) { return map.keyframe(map.keyframe_ids().front())->cameras[0]; }
  MapPoint& point(Map& map) { return *map.point(map.all_points().begin()->first); }

  fs::path dir_;
};

TEST_F(HostileMap, TheSmallMapLoads) { EXPECT_EQ(load_error([](Map&) {}), ""); }

TEST_F(HostileMap, KeypointValuesOutOfRangeAreRefused) {
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.keypoints[1].octave = 1000000; }).find("octave 1000000"),
            std::string::npos);
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.keypoints[1].octave = -5; }).find("octave -5"),
            std::string::npos);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.keypoints[2].uv.x() = nan; }).find("keypoint 2 at"),
            std::string::npos);
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.keypoints[2].uv.y() = 1e30f; }).find("far outside"),
            std::string::npos);
  EXPECT_NE(load_error([&](Map& m) { camera(m).depth[0] = nan; }).find("keypoint depth"), std::string::npos);
}

TEST_F(HostileMap, PyramidAndImageSizeOutOfRangeAreRefused) {
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.levels = 0; }).find("pyramid levels 0"), std::string::npos);
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.levels = 100000; }).find("pyramid levels 100000"),
            std::string::npos);
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.scale_factor = std::nanf(""); }).find("scale factor"),
            std::string::npos);
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.image_width = 0; }).find("image size 0x480"),
            std::string::npos);
}

TEST_F(HostileMap, PointDistancesThatAreNanOrInvertedAreRefused) {
  EXPECT_NE(load_error([&](Map& m) { point(m).min_distance = std::nan(""); }).find("distance range"),
            std::string::npos);
  EXPECT_NE(load_error([&](Map& m) {
              point(m).min_distance = 20.0;
              point(m).max_distance = 2.0;
            }).find("inverted"),
            std::string::npos);
}

// Defect 9 too: descriptor shapes that disagree are named with the file, not met mid-run.
TEST_F(HostileMap, DescriptorShapesThatDisagreeAreRefused) {
  const std::string e = load_error([&](Map& m) { point(m).descriptor = cv::Mat(1, 64, CV_8U, cv::Scalar(1)); });
  EXPECT_NE(e.find("inconsistent map: the descriptors of map point"), std::string::npos) << e;
  EXPECT_NE(load_error([&](Map& m) { camera(m).features.descriptors = cv::Mat(5, 32, CV_8U, cv::Scalar(1)); })
                .find("5 descriptors for 6 keypoints"),
            std::string::npos);
}

// The rig section of a file whose header fingerprint matches the rig was never compared with
// it: a header from one rig and the sections of another loaded.
TEST_F(HostileMap, RigSectionMustAgreeWithTheHeaderFingerprint) {
  const Rig rig = one_camera_rig(), other = one_camera_rig(460.0);
  const std::string a = path("a.map"), b = path("b.map"), mixed = path("mixed.map");
  save_map(a, *test::small_valid_map(rig), rig);
  save_map(b, *test::small_valid_map(other), other);
  auto bytes = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string header = bytes(a).substr(0, 52), sections = bytes(b).substr(52);  // 52: the header (map_io.cpp)
  std::ofstream(mixed, std::ios::binary) << header << sections;
  try {
    load_map(mixed, rig);
    ADD_FAILURE() << "a map whose rig section is another rig's loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the rig section disagrees with the header's calibration fingerprint"),
              std::string::npos)
        << e.what();
  }
}

// Found by fuzz_map (scripts/fuzz.sh, -timeout=5): a matrix record of 2^31 - 1 rows and 0 columns
// passed the size check (0 bytes needed) and the loader looped over every empty row.
TEST(HostileMapRecords, RowsOfZeroColumnsAreRefused) {
  const int32_t header[3] = {CV_8U, std::numeric_limits<int32_t>::max(), 0};  // type, rows, cols
  uint8_t bytes[sizeof(header)];
  std::memcpy(bytes, header, sizeof(header));
  ByteReader in(bytes, sizeof(bytes), "fuzz.map", "keyframes section");
  try {
    map_io::read_mat(in, "descriptor");
    FAIL() << "a 2147483647 x 0 matrix was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "fuzz.map");
    EXPECT_NE(std::string(e.what()).find("2147483647 rows of 0 columns"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace geoflow
