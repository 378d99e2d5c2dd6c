// The vocabulary lookup order of geoflow run, localize and vocab info.
#include "app/default_vocabulary.h"

#include <filesystem>

namespace geoflow::app {

namespace fs = std::filesystem;

std::string default_vocabulary_beside(const std::string& executable) {
  if (executable.empty()) return "";
  std::error_code ec;
  const fs::path candidate = (fs::path(executable).parent_path() / kDefaultVocabularyRelative).lexically_normal();
  return fs::is_regular_file(candidate, ec) ? candidate.string() : "";
}

std::string default_vocabulary_path() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? "" : default_vocabulary_beside(exe.string());
}

VocabularyChoice choose_vocabulary(const std::string& flag, const std::string& config_value,
                                   const std::string& default_path) {
  if (flag == kNoVocabulary) return {"", "no vocabulary (--vocabulary none)"};
  if (!flag.empty()) return {flag, "vocabulary " + flag + " (--vocabulary)"};
  if (config_value == kNoVocabulary) return {"", "no vocabulary (loop.vocabulary: none in the config)"};
  if (!config_value.empty()) return {config_value, "vocabulary " + config_value + " (loop.vocabulary in the config)"};
  if (!default_path.empty())
    return {default_path, "vocabulary " + default_path + " (the default one the build trained; --vocabulary overrides it)"};
  return {"",
          "no vocabulary: no --vocabulary, no loop.vocabulary, and no default vocabulary beside the program "
          "(<bin>/" + std::string(kDefaultVocabularyRelative) + "; the build makes it when GEOFLOW_DEFAULT_VOCABULARY is ON and "
          "the photos could be fetched)"};
}

}  // namespace geoflow::app
