// The place-recognition vocabulary a saved map goes with: stored whole in the map file, or named
// by checksum when it is a vocabulary every geoflow build has (the build's default one).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "features/orb/vocabulary.h"

namespace geoflow {

struct MapVocabulary {
  enum class Kind {
    kNone,      // the map was saved without a vocabulary (or by format version 1)
    kEmbedded,  // `vocabulary` holds it, as loaded from the map file
    kReference  // only `checksum` and `words`: the reader must find a vocabulary with that checksum
  };
  Kind kind = Kind::kNone;
  std::shared_ptr<const Vocabulary> vocabulary;  // kEmbedded
  uint64_t checksum = 0;  // vocabulary_identity() of the vocabulary, for both kinds
  uint64_t words = 0;
};

// The checksum of a vocabulary's binary form (features/orb/vocabulary_io.h): equal for equal
// trees and weights, whichever file format they were loaded from.
uint64_t vocabulary_identity(const Vocabulary& vocabulary);

MapVocabulary embedded_map_vocabulary(std::shared_ptr<const Vocabulary> vocabulary);
MapVocabulary referenced_map_vocabulary(const Vocabulary& vocabulary);

// A checksum as 16 hex digits, as the messages about vocabularies show it.
std::string checksum_hex(uint64_t checksum);

// "an embedded vocabulary (k 10, L 5, 61234 words, checksum 0123abcd...)", "a reference to ...",
// "no vocabulary".
std::string describe_map_vocabulary(const MapVocabulary& vocabulary);

}  // namespace geoflow
