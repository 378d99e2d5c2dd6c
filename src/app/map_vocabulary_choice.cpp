#include "app/map_vocabulary_choice.h"

#include "app/default_vocabulary.h"
#include "common/error.h"
#include "features/orb/vocabulary_io.h"

namespace geoflow::app {
namespace {

std::shared_ptr<const Vocabulary> load_shared(const std::string& path) {
  return std::make_shared<const Vocabulary>(load_vocabulary(path));
}

}  // namespace

ChosenVocabulary vocabulary_for_map(const std::string& map_path, const MapVocabulary& in_map, const std::string& flag,
                                    const std::string& config_value, const std::string& default_path) {
  const std::string carries = "the map carries " + describe_map_vocabulary(in_map);
  if (flag == kNoVocabulary) return {nullptr, "", "no vocabulary (--vocabulary none; " + carries + ")"};
  if (!flag.empty()) return {load_shared(flag), flag, "vocabulary " + flag + " (--vocabulary; " + carries + ")"};

  switch (in_map.kind) {
    case MapVocabulary::Kind::kEmbedded:
      return {in_map.vocabulary, "", "the vocabulary " + map_path + " carries (" + describe_map_vocabulary(in_map) + ")"};
    case MapVocabulary::Kind::kReference: {
      if (default_path.empty()) {
        throw InputError(map_path, "the map was saved with the default vocabulary of a geoflow build (checksum " +
                                       checksum_hex(in_map.checksum) + ", " + std::to_string(in_map.words) +
                                       " words), and this build has no default vocabulary: give that vocabulary with "
                                       "--vocabulary FILE");
      }
      std::shared_ptr<const Vocabulary> fallback = load_shared(default_path);
      const uint64_t identity = vocabulary_identity(*fallback);
      if (identity != in_map.checksum) {
        throw InputError(map_path, "the map was saved with another build's default vocabulary (checksum " +
                                       checksum_hex(in_map.checksum) + ", " + std::to_string(in_map.words) +
                                       " words) than this build's (" + default_path + ", checksum " + checksum_hex(identity) +
                                       ", " + std::to_string(fallback->num_words()) +
                                       " words): give the map's vocabulary with --vocabulary FILE");
      }
      return {fallback, default_path,
              "the default vocabulary " + default_path + " (the map refers to it by checksum " + checksum_hex(identity) + ")"};
    }
    case MapVocabulary::Kind::kNone:
      break;
  }
  if (config_value == kNoVocabulary) return {nullptr, "", "no vocabulary (loop.vocabulary: none; " + carries + ")"};
  if (!config_value.empty()) {
    return {load_shared(config_value), config_value, "vocabulary " + config_value + " (loop.vocabulary; " + carries + ")"};
  }
  throw InputError(map_path,
                   "the map carries no vocabulary (saved without one, or by a geoflow before map format version 2): "
                   "give the vocabulary it was built with, --vocabulary FILE or loop.vocabulary in the config "
                   "(docs/vocabulary.md)");
}

MapVocabulary map_vocabulary_to_save(const std::shared_ptr<const Vocabulary>& vocabulary,
                                     const std::string& default_path) {
  if (!vocabulary) return {};
  if (!default_path.empty()) {
    try {
      if (vocabulary_identity(*vocabulary) == vocabulary_identity(load_vocabulary(default_path))) {
        return referenced_map_vocabulary(*vocabulary);
      }
    } catch (const Error&) {
      // An unreadable default: store the vocabulary whole, which needs nothing from this build.
    }
  }
  return embedded_map_vocabulary(vocabulary);
}

}  // namespace geoflow::app
