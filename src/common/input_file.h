// The first check on a file the user names as an input (vocabulary, camchain, map, config):
// it exists and is a regular file, else an InputError that says which input was expected.
#pragma once

#include <string>

namespace geoflow {

// Throws InputError(path, ...) when `path` does not exist ("no such <what>"), is a directory
// ("is a directory, not a <what>") or is not a regular file (a device, a socket, a FIFO).
void require_input_file(const std::string& path, const std::string& what);

}  // namespace geoflow
