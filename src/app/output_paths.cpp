#include "app/output_paths.h"

#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "common/error.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

// The path with links, "." and ".." resolved as far as it exists (the rest appended).
fs::path resolved(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? fs::path(path).lexically_normal() : p;
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool eq = fs::equivalent(a, b, ec);  // hard links too
    if (!ec) return eq;
  }
  return a == b;
}

bool inside(const fs::path& file, const fs::path& folder) {
  auto f = file.begin();
  for (auto d = folder.begin(); d != folder.end(); ++d, ++f) {
    if (d->empty()) continue;  // a trailing separator
    if (f == file.end() || *f != *d) return false;
  }
  return f != file.end();
}

void check_writable(const NamedPath& out) {
  const fs::path p(out.path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw Error(out.option + " " + out.path + ": is a directory, not a file to write");
  fs::path folder = p.parent_path();
  if (folder.empty()) folder = ".";
  if (!fs::exists(folder, ec)) {
    throw Error(out.option + " " + out.path + ": the folder " + folder.string() + " does not exist");
  }
  if (!fs::is_directory(folder, ec)) {
    throw Error(out.option + " " + out.path + ": " + folder.string() + " is not a folder");
  }
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    throw Error(out.option + " " + out.path + ": the folder " + folder.string() + " is not writable");
  }
}

}  // namespace

void check_output_paths(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& input_files,
                        const std::vector<NamedPath>& input_folders) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const NamedPath& out = outputs[i];
    if (out.path.empty()) continue;
    check_writable(out);
    const fs::path p = resolved(out.path);
    for (std::size_t j = 0; j < i; ++j) {
      if (!outputs[j].path.empty() && same_file(p, resolved(outputs[j].path))) {
        throw Error(out.option + " " + out.path + " is the same file as " + outputs[j].option + " " +
                    outputs[j].path + ": give each output its own file");
      }
    }
    for (const NamedPath& in : input_files) {
      if (!in.path.empty() && same_file(p, resolved(in.path))) {
        throw Error(out.option + " " + out.path + " is the input " + in.option + " " + in.path +
                    ": writing it would destroy the input; choose another output file");
      }
    }
    std::error_code ec;
    for (const NamedPath& in : input_folders) {
      if (in.path.empty() || !fs::exists(p, ec)) continue;
      if (inside(p, resolved(in.path))) {
        throw Error(out.option + " " + out.path + " is a file of the input " + in.option + " " + in.path +
                    ": writing it would destroy the input; choose another output file");
      }
    }
  }
}

}  // namespace geoflow
