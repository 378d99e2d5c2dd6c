#include "io/file_checks.h"

#include "common/input_file.h"

namespace geoflow {

bool optional_input_file(const std::filesystem::path& p) {
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(p, ec))) return false;
  require_input_file(p.string(), "file");
  return true;
}

}  // namespace geoflow
