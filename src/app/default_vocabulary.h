// Which place-recognition vocabulary a command uses: --vocabulary, else the config's
// loop.vocabulary, else the default vocabulary the build trained (docs/vocabulary.md).
#pragma once

#include <string>

namespace geoflow::app {

// The word that, as --vocabulary or loop.vocabulary, asks for no vocabulary at all (and so no
// default either): relocalization, loop closure and merging then stay off, as before the
// default vocabulary existed.
inline constexpr const char* kNoVocabulary = "none";

// Where the default vocabulary lies relative to the program: <bin>/../share/geoflow/, which is
// both the build tree's layout (build/bin/geoflow, build/share/geoflow/) and an installed
// one (<prefix>/bin/geoflow, <prefix>/share/geoflow/).
inline constexpr const char* kDefaultVocabularyRelative = "../share/geoflow/orb_default.gfvoc";

// The default vocabulary for the program at `executable` when that file exists, else "".
std::string default_vocabulary_beside(const std::string& executable);

// The same for the running program (/proc/self/exe), else "".
std::string default_vocabulary_path();

struct VocabularyChoice {
  std::string path;    // "" when no vocabulary is to be used
  std::string reason;  // why: which source gave it, or why there is none (for the run log)
};

// flag: --vocabulary ("" when not given); config_value: loop.vocabulary ("" when unset);
// default_path: default_vocabulary_path() ("" when the build made none). The first one given
// wins; "none" stops the search with no vocabulary. Does not open the file: a named file that
// cannot be read is the loader's error, naming it.
VocabularyChoice choose_vocabulary(const std::string& flag, const std::string& config_value,
                                   const std::string& default_path);

}  // namespace geoflow::app
