// Fuzz-target helper: most geoflow readers take a path, so each input is written to one file per
// process (in TMPDIR, else /tmp) and the reader is pointed at it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "common/error.h"

namespace geoflow::fuzz {

// Writes `size` bytes to <TMPDIR>/geoflow_fuzz_<pid><suffix> (the same file every call; the
// suffix keeps the extension a reader may look at) and returns its path.
inline std::string write_input_file(const uint8_t* data, std::size_t size, const std::string& suffix) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/geoflow_fuzz_" +
                           std::to_string(::getpid()) + suffix;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();  // the harness, not the reader, failed: stop rather than fuzz nothing
  return path;
}

// Hands `path` to each reader in turn. A geoflow::Error is a reader's expected answer to bad
// bytes; anything else (another exception, a crash, a sanitizer report) escapes to libFuzzer.
template <typename... Reader>
void read_with_each(const std::string& path, const Reader&... readers) {
  const auto read = [&path](const auto& reader) {
    try {
      reader(path);
    } catch (const geoflow::Error&) {
    }
  };
  (read(readers), ...);
}

}  // namespace geoflow::fuzz
