// Small file-system questions the dataset readers ask (no exception: a path that cannot be
// inspected counts as absent, and the reader then names what it expected).
#pragma once

#include <filesystem>
#include <system_error>

namespace geoflow {

inline bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

// For an optional input file: true when `p` is a regular file, false when nothing is there;
// InputError when something else is (a folder named camchain.yaml must not silently count as
// "no camchain").
bool optional_input_file(const std::filesystem::path& p);

inline bool is_dir(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p, ec);
}

}  // namespace geoflow
