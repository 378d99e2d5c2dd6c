#include "common/input_file.h"

#include <filesystem>
#include <system_error>

#include "common/error.h"

namespace geoflow {

void require_input_file(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(path, "no such " + what);
  if (fs::is_directory(st)) throw InputError(path, "is a directory, not a " + what);
  if (!fs::is_regular_file(st)) throw InputError(path, "is not a regular file (expected a " + what + ")");
}

}  // namespace geoflow
