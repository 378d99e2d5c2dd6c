#include "map/map_vocabulary.h"

#include <cstdio>

#include "features/orb/vocabulary_io.h"

namespace geoflow {

uint64_t vocabulary_identity(const Vocabulary& vocabulary) {
  const std::string bytes = vocabulary_to_binary(vocabulary);
  return vocabulary_checksum(bytes.data(), bytes.size());
}

MapVocabulary embedded_map_vocabulary(std::shared_ptr<const Vocabulary> vocabulary) {
  MapVocabulary v;
  if (!vocabulary) return v;
  v.kind = MapVocabulary::Kind::kEmbedded;
  v.checksum = vocabulary_identity(*vocabulary);
  v.words = vocabulary->num_words();
  v.vocabulary = std::move(vocabulary);
  return v;
}

MapVocabulary referenced_map_vocabulary(const Vocabulary& vocabulary) {
  MapVocabulary v;
  v.kind = MapVocabulary::Kind::kReference;
  v.checksum = vocabulary_identity(vocabulary);
  v.words = vocabulary.num_words();
  return v;
}

std::string checksum_hex(uint64_t checksum) {
  char s[17];
  std::snprintf(s, sizeof(s), "%016llx", static_cast<unsigned long long>(checksum));
  return s;
}

std::string describe_map_vocabulary(const MapVocabulary& v) {
  const std::string checksum = checksum_hex(v.checksum);
  switch (v.kind) {
    case MapVocabulary::Kind::kNone:
      return "no vocabulary";
    case MapVocabulary::Kind::kEmbedded:
      return "an embedded vocabulary (k " + std::to_string(v.vocabulary->branching()) + ", L " +
             std::to_string(v.vocabulary->levels()) + ", " + std::to_string(v.words) + " words, checksum " + checksum + ")";
    case MapVocabulary::Kind::kReference:
      return "a reference to a vocabulary of " + std::to_string(v.words) + " words, checksum " + checksum;
  }
  return "no vocabulary";
}

}  // namespace geoflow
