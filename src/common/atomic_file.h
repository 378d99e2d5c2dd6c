// Atomic file output: every file geoflow writes (trajectories, stats, maps, vocabularies,
// calibrations) goes through here, so a full disk or a crash never leaves a half-written file.
#pragma once

#include <functional>
#include <string>

namespace geoflow {

// Writes `path` atomically: `write` fills a temporary file beside it (same folder, named
// path + ".tmp"), which is flushed to disk and renamed over `path`. On any failure (an
// exception from `write`, a short write, a failed fsync or rename) the temporary file is removed,
// `path` keeps its old content (or stays absent) and geoflow::Error names `path` and the reason.
// `write` gets the open file descriptor and the temporary file's name (for its own messages).
void write_file_atomically(const std::string& path, const std::function<void(int fd, const std::string& tmp)>& write);

// The same for bytes already in memory.
void write_file_atomically(const std::string& path, const std::string& bytes);

// Writes all of `data` to `fd` (retrying short writes and EINTR); Error naming `name` on failure.
void write_all(int fd, const void* data, std::size_t size, const std::string& name);

}  // namespace geoflow
