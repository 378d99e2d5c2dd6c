// The vocabulary of a command that works in a saved map (run --load-map, localize --map): the
// flag, else the one the map carries, else loop.vocabulary; and what --save-map stores.
#pragma once

#include <memory>
#include <string>

#include "features/orb/vocabulary.h"
#include "map/map_vocabulary.h"

namespace geoflow::app {

struct ChosenVocabulary {
  std::shared_ptr<const Vocabulary> vocabulary;  // null: none ("--vocabulary none")
  std::string path;                              // the file it was read from; "" when embedded
  std::string reason;                            // for the log: where it came from
};

// flag: --vocabulary ("" when not given, "none" for no vocabulary); config_value:
// loop.vocabulary as the config gave it; default_path: default_vocabulary_path(). The map's own
// vocabulary comes before the config's and the default: it is the one the map was built with.
// Throws InputError naming map_path when the map carries none and neither the flag nor the
// config gives one, or when it refers (by checksum) to a default vocabulary this build lacks or
// has a different one of; InputError naming the vocabulary file when that cannot be read.
ChosenVocabulary vocabulary_for_map(const std::string& map_path, const MapVocabulary& in_map, const std::string& flag,
                                    const std::string& config_value, const std::string& default_path);

// What --save-map stores beside the map: a checksum reference when `vocabulary` is the default
// vocabulary at default_path, the whole vocabulary otherwise, nothing without one.
MapVocabulary map_vocabulary_to_save(const std::shared_ptr<const Vocabulary>& vocabulary,
                                     const std::string& default_path);

}  // namespace geoflow::app
