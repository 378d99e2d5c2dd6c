// Robust YAML loading (EuRoC/OpenCV `%YAML:1.0` headers, `!!opencv-matrix` maps) and typed
// getters that throw InputError naming the file, the key path and the line of the bad value.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace geoflow {

// A YAML node together with where it came from, so that every error can say
// "FILE:LINE: key.path: what is wrong". Copies are cheap (yaml-cpp nodes are shared handles).
class YamlNode {
 public:
  YamlNode(YAML::Node node, std::string file, std::string key_path, int fallback_line = 0);

  const std::string& file() const { return file_; }
  // Dotted path from the document root, e.g. "cam1.intrinsics[2]"; empty for the root.
  const std::string& key_path() const { return key_path_; }
  // 1-based line of this node in the file (0 when unknown).
  int line() const;
  const YAML::Node& raw() const { return node_; }

  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_scalar() const { return node_.IsScalar(); }
  bool is_null() const { return node_.IsNull(); }

  // Map access. child() throws "missing key" when absent; optional_child() returns nullopt.
  bool has(const std::string& key) const;
  YamlNode child(const std::string& key) const;
  std::optional<YamlNode> optional_child(const std::string& key) const;
  // Keys of a map in file order (throws when this is not a map).
  std::vector<std::string> keys() const;
  // Throws for a key not in `allowed` (typos) or a key given twice.
  void check_keys(const std::vector<std::string>& allowed) const;

  // Sequence access.
  std::size_t size() const;  // sequence length (throws when this is not a sequence)
  YamlNode at(std::size_t index) const;

  // Scalars. Numbers must be finite: NaN and infinity are rejected.
  double as_double() const;
  int64_t as_int64() const;
  int as_int() const;
  bool as_bool() const;
  std::string as_string() const;

  // Sequences of numbers; expected_size < 0 accepts any length.
  std::vector<double> as_doubles(int expected_size = -1) const;
  std::vector<int> as_ints(int expected_size = -1) const;

  // A rows x cols matrix written as any of: a sequence of row sequences (Kalibr), a flat
  // row-major sequence, or a map {rows, cols, data} (EuRoC T_BS, OpenCV !!opencv-matrix).
  Eigen::MatrixXd as_matrix(int rows, int cols) const;

  // Convenience: child(key).as_...().
  double get_double(const std::string& key) const { return child(key).as_double(); }
  int get_int(const std::string& key) const { return child(key).as_int(); }
  std::string get_string(const std::string& key) const { return child(key).as_string(); }

  // Throws InputError(file, "key.path: message", line).
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string child_path(const std::string& key) const;
  std::string scalar_text(const char* expected) const;

  YAML::Node node_;
  std::string file_;
  std::string key_path_;
  int fallback_line_;
};

// Loads a YAML file. Missing/unreadable file and parse errors throw InputError (with the line).
// A first line `%YAML:1.0` (EuRoC, OpenCV FileStorage; not valid YAML 1.2) is blanked out so that
// line numbers stay right; a following `---` is fine.
YamlNode load_yaml_file(const std::string& path);

// Same as load_yaml_file on text already in memory; `name` is used in error messages.
YamlNode parse_yaml_text(const std::string& text, const std::string& name);

// Shortest decimal text that reads back to exactly the same double (std::to_chars), which is
// what every writer in io uses so that write -> read round trips are bit-exact.
std::string format_double_exact(double value);

// "[a, b, c]" with format_double_exact for each value.
std::string format_flow_sequence(const std::vector<double>& values);

// A string as a YAML scalar: plain when safe, double-quoted (with escapes) otherwise.
std::string yaml_quote(const std::string& text);

}  // namespace geoflow
