// Which vocabulary a command in a saved map uses (flag, then the map's own, then the config's)
// and what --save-map stores (a reference for the build's default, the whole vocabulary else).
#include "app/map_vocabulary_choice.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "common/error.h"
#include "features/orb/vocabulary_io.h"
#include "map/four_word_vocabulary.h"

namespace geoflow::app {
namespace {

namespace fs = std::filesystem;

class MapVocabularyChoice : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("geoflow_map_voc_choice_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    save_vocabulary_binary(path("default.gfvoc"), *default_);
    save_vocabulary_binary(path("other.gfvoc"), *other_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  uint64_t id_of(const ChosenVocabulary& c) const { return vocabulary_identity(*c.vocabulary); }
  // The message of the InputError vocabulary_for_map throws, naming the map ("" when none).
  std::string refusal(const MapVocabulary& in_map, const std::string& flag, const std::string& config,
                      const std::string& default_path) {
    try {
      vocabulary_for_map("m.map", in_map, flag, config, default_path);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "m.map");
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  std::shared_ptr<const Vocabulary> default_ = test::four_word_vocabulary(1.0), other_ = test::four_word_vocabulary(2.0);
};

TEST_F(MapVocabularyChoice, TheFlagWinsThenTheMapsOwnThenTheConfig) {
  const MapVocabulary embedded = embedded_map_vocabulary(other_);
  // The flag over the map's own.
  ChosenVocabulary c = vocabulary_for_map("m.map", embedded, path("default.gfvoc"), "", path("default.gfvoc"));
  EXPECT_EQ(id_of(c), vocabulary_identity(*default_));
  EXPECT_EQ(c.path, path("default.gfvoc"));
  EXPECT_EQ(vocabulary_for_map("m.map", embedded, "none", "", "").vocabulary, nullptr);
  // The map's own over the config and the default.
  c = vocabulary_for_map("m.map", embedded, "", path("default.gfvoc"), path("default.gfvoc"));
  EXPECT_EQ(c.vocabulary, other_);
  EXPECT_EQ(c.path, "");
  EXPECT_NE(c.reason.find("the vocabulary m.map carries"), std::string::npos) << c.reason;
  // A reference is the default when the checksums agree.
  c = vocabulary_for_map("m.map", referenced_map_vocabulary(*default_), "", "", path("default.gfvoc"));
  EXPECT_EQ(id_of(c), vocabulary_identity(*default_));
  EXPECT_EQ(c.path, path("default.gfvoc"));
  // A map without one: the config's; without a config, not the default but an error.
  c = vocabulary_for_map("m.map", MapVocabulary(), "", path("other.gfvoc"), path("default.gfvoc"));
  EXPECT_EQ(id_of(c), vocabulary_identity(*other_));
  EXPECT_EQ(vocabulary_for_map("m.map", MapVocabulary(), "", "none", path("default.gfvoc")).vocabulary, nullptr);
  const std::string none = refusal(MapVocabulary(), "", "", path("default.gfvoc"));
  EXPECT_NE(none.find("the map carries no vocabulary"), std::string::npos) << none;
  EXPECT_NE(none.find("--vocabulary FILE"), std::string::npos) << none;
}

TEST_F(MapVocabularyChoice, AReferenceToAnotherDefaultOrToNoneIsRefusedNamingTheMap) {
  const MapVocabulary reference = referenced_map_vocabulary(*other_);
  const std::string mismatch = refusal(reference, "", "", path("default.gfvoc"));
  EXPECT_NE(mismatch.find("another build's default vocabulary"), std::string::npos) << mismatch;
  EXPECT_NE(mismatch.find(path("default.gfvoc")), std::string::npos) << mismatch;
  const std::string absent = refusal(reference, "", "", "");
  EXPECT_NE(absent.find("this build has no default vocabulary"), std::string::npos) << absent;
  // The flag still works for such a map.
  EXPECT_EQ(id_of(vocabulary_for_map("m.map", reference, path("other.gfvoc"), "", "")), vocabulary_identity(*other_));
  // A flag naming a missing file is the vocabulary loader's error, naming that file.
  EXPECT_THROW(vocabulary_for_map("m.map", reference, path("absent.gfvoc"), "", ""), InputError);
}

TEST_F(MapVocabularyChoice, SaveStoresAReferenceForTheDefaultAndTheWholeVocabularyOtherwise) {
  EXPECT_EQ(map_vocabulary_to_save(nullptr, path("default.gfvoc")).kind, MapVocabulary::Kind::kNone);
  // Equal trees and weights are the default, however they were loaded.
  const auto loaded_default = std::make_shared<const Vocabulary>(load_vocabulary(path("default.gfvoc")));
  const MapVocabulary reference = map_vocabulary_to_save(loaded_default, path("default.gfvoc"));
  EXPECT_EQ(reference.kind, MapVocabulary::Kind::kReference);
  EXPECT_EQ(reference.checksum, vocabulary_identity(*default_));
  EXPECT_EQ(map_vocabulary_to_save(other_, path("default.gfvoc")).kind, MapVocabulary::Kind::kEmbedded);
  EXPECT_EQ(map_vocabulary_to_save(default_, "").kind, MapVocabulary::Kind::kEmbedded);  // no default here
  EXPECT_EQ(map_vocabulary_to_save(default_, path("absent.gfvoc")).kind, MapVocabulary::Kind::kEmbedded);
}

}  // namespace
}  // namespace geoflow::app
