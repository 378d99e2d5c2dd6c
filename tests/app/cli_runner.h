// Runs the built geoflow program (GEOFLOW_BIN) with arguments and captures what it prints: the
// one way the command-line tests of tests/app call it.
#pragma once

#include <sys/wait.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cli_test {

struct CliResult {
  int exit_code = -1;  // -1 when the program did not exit normally or could not be started
  std::string output;  // stdout and stderr together
};

// A path or argument in single quotes for the shell (the tests' paths hold no quote).
inline std::string shell_quoted(const std::string& s) { return "'" + s + "'"; }

inline CliResult run_geoflow(const std::string& args) {
  const std::string cmd = std::string("'") + GEOFLOW_BIN + "' " + args + " 2>&1";
  CliResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The whole file as a string ("" when it cannot be read).
inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A test suite's scratch folder under the temp directory (prefix + process id), made empty-new
// by make_scratch_dir and removed with its files by remove_scratch_dir.
inline std::filesystem::path* make_scratch_dir(const std::string& prefix) {
  auto* dir = new std::filesystem::path(std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid())));
  std::filesystem::create_directories(*dir);
  return dir;
}
inline void remove_scratch_dir(std::filesystem::path** dir) {
  std::error_code ec;
  std::filesystem::remove_all(**dir, ec);
  delete *dir;
  *dir = nullptr;
}

}  // namespace cli_test
