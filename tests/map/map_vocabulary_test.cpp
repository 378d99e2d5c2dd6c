// Maps carry their vocabulary (issue 14): save_map stores it whole or as a checksum reference,
// load_map_with_vocabulary gives it back; format version 1 maps, which have none, still load.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "features/orb/vocabulary_io.h"
#include "map/binary_stream.h"
#include "map/map_file_bytes.h"
#include "map/map_io.h"
#include "map/map_vocabulary.h"
#include "map/four_word_vocabulary.h"
#include "map/small_valid_map.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

Rig one_camera_rig() {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215, 248.375}, {}),
                  SE3()});
  return rig;
}

using test::four_word_vocabulary;

using test::get_u32;
using test::kSectionsAt;
using test::kVersionAt;
using test::read_bytes;
using test::write_bytes;

class MapVocabularyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("geoflow_map_vocabulary_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    map_ = test::small_valid_map(rig_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string load_error(const std::string& file) {
    try {
      load_map_with_vocabulary(file, rig_);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  Rig rig_ = one_camera_rig();
  std::unique_ptr<Map> map_;
};

TEST_F(MapVocabularyTest, IdentityIsTheChecksumOfTheBinaryFormAndTellsVocabulariesApart) {
  const auto a = four_word_vocabulary(1.0);
  const std::string bytes = vocabulary_to_binary(*a);
  EXPECT_EQ(vocabulary_identity(*a), vocabulary_checksum(bytes.data(), bytes.size()));
  EXPECT_EQ(vocabulary_identity(*a), vocabulary_identity(*four_word_vocabulary(1.0)));
  EXPECT_NE(vocabulary_identity(*a), vocabulary_identity(*four_word_vocabulary(2.0)));  // other weights
  // The text form of the same tree has the same identity.
  const Vocabulary from_text = parse_vocabulary_text(vocabulary_to_text(*a), "voc.txt");
  EXPECT_EQ(vocabulary_identity(from_text), vocabulary_identity(*a));
}

TEST_F(MapVocabularyTest, AnEmbeddedVocabularyComesBackAndTheFileSavesAgainByteForByte) {
  const auto vocabulary = four_word_vocabulary();
  save_map(path("a.map"), *map_, rig_, embedded_map_vocabulary(vocabulary));
  LoadedMap loaded = load_map_with_vocabulary(path("a.map"), rig_);
  ASSERT_EQ(loaded.vocabulary.kind, MapVocabulary::Kind::kEmbedded);
  ASSERT_TRUE(loaded.vocabulary.vocabulary);
  EXPECT_EQ(vocabulary_identity(*loaded.vocabulary.vocabulary), vocabulary_identity(*vocabulary));
  EXPECT_EQ(loaded.vocabulary.words, 4u);
  EXPECT_EQ(loaded.map->num_keyframes(), map_->num_keyframes());
  EXPECT_EQ(get_u32(read_bytes(path("a.map")), kVersionAt), kMapFormatVersion);
  EXPECT_EQ(get_u32(read_bytes(path("a.map")), kSectionsAt), 5u);
  save_map(path("b.map"), *loaded.map, rig_, loaded.vocabulary);
  EXPECT_EQ(read_bytes(path("a.map")), read_bytes(path("b.map")));
  EXPECT_NE(describe_map_vocabulary(loaded.vocabulary).find("embedded vocabulary (k 2, L 2, 4 words"), std::string::npos);
}

TEST_F(MapVocabularyTest, AReferenceKeepsOnlyTheChecksumAndWordCount) {
  const auto vocabulary = four_word_vocabulary();
  save_map(path("r.map"), *map_, rig_, referenced_map_vocabulary(*vocabulary));
  save_map(path("e.map"), *map_, rig_, embedded_map_vocabulary(vocabulary));
  const LoadedMap loaded = load_map_with_vocabulary(path("r.map"), rig_);
  EXPECT_EQ(loaded.vocabulary.kind, MapVocabulary::Kind::kReference);
  EXPECT_FALSE(loaded.vocabulary.vocabulary);
  EXPECT_EQ(loaded.vocabulary.checksum, vocabulary_identity(*vocabulary));
  EXPECT_EQ(loaded.vocabulary.words, 4u);
  EXPECT_LT(fs::file_size(path("r.map")), fs::file_size(path("e.map")));
}

TEST_F(MapVocabularyTest, AMapWithoutOneSaysSo) {
  save_map(path("n.map"), *map_, rig_);
  EXPECT_EQ(get_u32(read_bytes(path("n.map")), kSectionsAt), 4u);
  const LoadedMap loaded = load_map_with_vocabulary(path("n.map"), rig_);
  EXPECT_EQ(loaded.vocabulary.kind, MapVocabulary::Kind::kNone);
  EXPECT_EQ(describe_map_vocabulary(loaded.vocabulary), "no vocabulary");
}

// A map written before the vocabulary section existed (format version 1: the same four
// sections) still loads; a version 1 header in front of a vocabulary section is refused.
TEST_F(MapVocabularyTest, VersionOneMapsLoadWithoutAVocabulary) {
  save_map(path("n.map"), *map_, rig_);
  std::vector<uint8_t> b = test::as_older_version(read_bytes(path("n.map")), 1);
  write_bytes(path("v1.map"), b);
  const LoadedMap loaded = load_map_with_vocabulary(path("v1.map"), rig_);
  EXPECT_EQ(loaded.vocabulary.kind, MapVocabulary::Kind::kNone);
  EXPECT_EQ(loaded.map->num_points(), map_->num_points());

  save_map(path("e.map"), *map_, rig_, embedded_map_vocabulary(four_word_vocabulary()));
  b = test::as_older_version(read_bytes(path("e.map")), 1);
  write_bytes(path("v1e.map"), b);
  EXPECT_NE(load_error(path("v1e.map")).find("version 1 map has no vocabulary section"), std::string::npos);
}

TEST_F(MapVocabularyTest, AnEmbeddedVocabularyThatDisagreesWithItsChecksumIsRefused) {
  MapVocabulary wrong = embedded_map_vocabulary(four_word_vocabulary());
  wrong.checksum += 1;  // as a file edited and re-signed would hold it
  save_map(path("w.map"), *map_, rig_, wrong);
  EXPECT_NE(load_error(path("w.map")).find("embedded vocabulary's checksum or word count differs"), std::string::npos);
  MapVocabulary no_tree;
  no_tree.kind = MapVocabulary::Kind::kEmbedded;
  EXPECT_THROW(save_map(path("x.map"), *map_, rig_, no_tree), Error);
  EXPECT_FALSE(fs::exists(path("x.map")));
}

}  // namespace
}  // namespace geoflow
