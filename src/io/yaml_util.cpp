#include "io/yaml_util.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"

namespace geoflow {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string kind_of(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a map";
    default: return "an undefined value";
  }
}

int mark_line(const YAML::Mark& mark) { return mark.is_null() ? 0 : mark.line + 1; }

// YAML requires unique keys but yaml-cpp keeps both entries and lookups see only the first, so a
// repeated key would silently lose a value: reject it everywhere in the document.
void check_unique_keys(const YAML::Node& node, const std::string& path, const std::string& file) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      check_unique_keys(node[i], path + "[" + std::to_string(i) + "]", file);
    }
  } else if (node.IsMap()) {
    std::vector<std::string> seen;
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string("?");
      const std::string child = path.empty() ? key : path + "." + key;
      if (entry.first.IsScalar()) {
        if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
          throw InputError(file, "key '" + child + "' is given twice", mark_line(entry.first.Mark()));
        }
        seen.push_back(key);
      }
      check_unique_keys(entry.second, child, file);
    }
  }
}

}  // namespace

YamlNode::YamlNode(YAML::Node node, std::string file, std::string key_path, int fallback_line)
    : node_(std::move(node)), file_(std::move(file)), key_path_(std::move(key_path)),
      fallback_line_(fallback_line) {}

int YamlNode::line() const {
  try {
    const int l = mark_line(node_.Mark());
    return l > 0 ? l : fallback_line_;
  } catch (const YAML::Exception&) {
    return fallback_line_;
  }
}

void YamlNode::fail(const std::string& message) const {
  throw InputError(file_, key_path_.empty() ? message : key_path_ + ": " + message, line());
}

std::string YamlNode::child_path(const std::string& key) const {
  return key_path_.empty() ? key : key_path_ + "." + key;
}

bool YamlNode::has(const std::string& key) const {
  if (!node_.IsMap()) return false;
  const YAML::Node& const_node = node_;  // const operator[] never inserts
  return const_node[key].IsDefined();
}

std::optional<YamlNode> YamlNode::optional_child(const std::string& key) const {
  if (!node_.IsMap()) {
    if (node_.IsNull() && key_path_.empty()) return std::nullopt;  // empty document
    fail("expected a map with key '" + key + "', got " + kind_of(node_));
  }
  const YAML::Node& const_node = node_;
  YAML::Node child_node = const_node[key];
  if (!child_node.IsDefined()) return std::nullopt;
  return YamlNode(child_node, file_, child_path(key), line());
}

YamlNode YamlNode::child(const std::string& key) const {
  if (!node_.IsMap()) {
    if (key_path_.empty() && node_.IsNull()) {
      throw InputError(file_, "the file is empty; missing key '" + key + "'", 0);
    }
    fail("expected a map with key '" + key + "', got " + kind_of(node_));
  }
  std::optional<YamlNode> c = optional_child(key);
  if (!c) {
    throw InputError(file_, "missing key '" + child_path(key) + "'", line());
  }
  return *c;
}

std::vector<std::string> YamlNode::keys() const {
  if (!node_.IsMap()) fail("expected a map, got " + kind_of(node_));
  std::vector<std::string> result;
  for (const auto& entry : node_) {
    if (!entry.first.IsScalar()) fail("map keys must be plain strings");
    result.push_back(entry.first.Scalar());
  }
  return result;
}

void YamlNode::check_keys(const std::vector<std::string>& allowed) const {
  if (node_.IsNull()) return;  // an empty section: nothing unknown in it
  if (!node_.IsMap()) fail("expected a map, got " + kind_of(node_));
  std::vector<std::string> seen;
  for (const auto& entry : node_) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string("?");
    int key_line = line();
    try {
      key_line = mark_line(entry.first.Mark());
    } catch (const YAML::Exception&) {
    }
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string known;
      for (const auto& a : allowed) known += (known.empty() ? "" : ", ") + a;
      throw InputError(file_, "unknown key '" + child_path(key) + "' (known keys" +
                                  (key_path_.empty() ? "" : " of '" + key_path_ + "'") + ": " +
                                  known + ")",
                       key_line);
    }
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      throw InputError(file_, "key '" + child_path(key) + "' is given twice", key_line);
    }
    seen.push_back(key);
  }
}

std::size_t YamlNode::size() const {
  if (!node_.IsSequence()) fail("expected a sequence, got " + kind_of(node_));
  return node_.size();
}

YamlNode YamlNode::at(std::size_t index) const {
  if (index >= size()) {
    fail("index " + std::to_string(index) + " out of range (" + std::to_string(size()) +
         " elements)");
  }
  const YAML::Node& const_node = node_;
  return YamlNode(const_node[index], file_, key_path_ + "[" + std::to_string(index) + "]", line());
}

std::string YamlNode::scalar_text(const char* expected) const {
  if (!node_.IsScalar()) fail(std::string("expected ") + expected + ", got " + kind_of(node_));
  return node_.Scalar();
}

double YamlNode::as_double() const {
  std::string text = scalar_text("a number");
  const std::string l = lower(text);
  if (l == ".nan" || l == "nan" || l == "-nan" || l == "+nan") fail("value is NaN");
  if (l == ".inf" || l == "-.inf" || l == "+.inf") fail("value is infinite (" + text + ")");
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;  // from_chars does not take a leading '+'
  double value = 0.0;
  const auto result = std::from_chars(begin, end, value);
  if (result.ec == std::errc::result_out_of_range) fail("number out of range: '" + text + "'");
  if (result.ec != std::errc() || result.ptr != end || begin == end) {
    fail("expected a number, got '" + text + "'");
  }
  if (std::isnan(value)) fail("value is NaN");
  if (std::isinf(value)) fail("value is infinite (" + text + ")");
  return value;
}

int64_t YamlNode::as_int64() const {
  std::string text = scalar_text("an integer");
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  int64_t value = 0;
  const auto result = std::from_chars(begin, end, value);
  if (result.ec == std::errc() && result.ptr == end && begin != end) return value;
  // Accept integral floating-point text such as "752.0" (some tools write every number so).
  double d = 0.0;
  const auto dres = std::from_chars(begin, end, d);
  if (dres.ec == std::errc() && dres.ptr == end && std::isfinite(d) && d == std::floor(d) &&
      std::abs(d) < 9.0e15) {
    return static_cast<int64_t>(d);
  }
  fail("expected an integer, got '" + text + "'");
}

int YamlNode::as_int() const {
  const int64_t v = as_int64();
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    fail("integer out of range: " + std::to_string(v));
  }
  return static_cast<int>(v);
}

bool YamlNode::as_bool() const {
  const std::string text = scalar_text("true or false");
  const std::string l = lower(text);
  if (l == "true" || l == "yes" || l == "on") return true;
  if (l == "false" || l == "no" || l == "off") return false;
  fail("expected true or false, got '" + text + "'");
}

std::string YamlNode::as_string() const { return scalar_text("a string"); }

std::vector<double> YamlNode::as_doubles(int expected_size) const {
  if (!node_.IsSequence()) {
    fail("expected a sequence of " +
         (expected_size >= 0 ? std::to_string(expected_size) + " " : std::string()) +
         "numbers, got " + kind_of(node_));
  }
  if (expected_size >= 0 && node_.size() != static_cast<std::size_t>(expected_size)) {
    fail("expected " + std::to_string(expected_size) + " values, got " +
         std::to_string(node_.size()));
  }
  std::vector<double> values;
  values.reserve(node_.size());
  for (std::size_t i = 0; i < node_.size(); ++i) values.push_back(at(i).as_double());
  return values;
}

std::vector<int> YamlNode::as_ints(int expected_size) const {
  if (!node_.IsSequence()) {
    fail("expected a sequence of " +
         (expected_size >= 0 ? std::to_string(expected_size) + " " : std::string()) +
         "integers, got " + kind_of(node_));
  }
  if (expected_size >= 0 && node_.size() != static_cast<std::size_t>(expected_size)) {
    fail("expected " + std::to_string(expected_size) + " values, got " +
         std::to_string(node_.size()));
  }
  std::vector<int> values;
  for (std::size_t i = 0; i < node_.size(); ++i) values.push_back(at(i).as_int());
  return values;
}

Eigen::MatrixXd YamlNode::as_matrix(int rows, int cols) const {
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  Eigen::MatrixXd m(rows, cols);
  if (node_.IsMap()) {
    const int r = child("rows").as_int();
    const int c = child("cols").as_int();
    if (r != rows || c != cols) {
      fail("expected a " + shape + " matrix, got rows: " + std::to_string(r) +
           ", cols: " + std::to_string(c));
    }
    const std::vector<double> data = child("data").as_doubles(rows * cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) m(i, j) = data[static_cast<std::size_t>(i * cols + j)];
    return m;
  }
  if (!node_.IsSequence()) fail("expected a " + shape + " matrix, got " + kind_of(node_));
  const bool nested = node_.size() > 0 && node_[0].IsSequence();
  if (nested) {
    if (node_.size() != static_cast<std::size_t>(rows)) {
      fail("expected a " + shape + " matrix (" + std::to_string(rows) + " rows), got " +
           std::to_string(node_.size()) + " rows");
    }
    for (int i = 0; i < rows; ++i) {
      const std::vector<double> row = at(static_cast<std::size_t>(i)).as_doubles(cols);
      for (int j = 0; j < cols; ++j) m(i, j) = row[static_cast<std::size_t>(j)];
    }
    return m;
  }
  if (node_.size() != static_cast<std::size_t>(rows * cols)) {
    fail("expected a " + shape + " matrix (" + std::to_string(rows) + " rows of " +
         std::to_string(cols) + " numbers, or " + std::to_string(rows * cols) +
         " numbers, or {rows, cols, data}), got " + std::to_string(node_.size()) + " values");
  }
  const std::vector<double> data = as_doubles(rows * cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = data[static_cast<std::size_t>(i * cols + j)];
  return m;
}

YamlNode parse_yaml_text(const std::string& original, const std::string& name) {
  std::string text = original;
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // UTF-8 byte-order mark
  // `%YAML:1.0` is OpenCV's spelling; yaml-cpp rejects it. Comment it out in place so that the
  // line numbers in later messages still match the file.
  if (text.compare(0, 6, "%YAML:") == 0) text.insert(0, "#");
  try {
    YAML::Node root = YAML::Load(text);
    check_unique_keys(root, "", name);
    return YamlNode(root, name, "");
  } catch (const YAML::ParserException& e) {
    throw InputError(name, "malformed YAML: " + e.msg, mark_line(e.mark));
  } catch (const YAML::Exception& e) {
    throw InputError(name, "malformed YAML: " + e.msg, mark_line(e.mark));
  }
}

YamlNode load_yaml_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "file not found");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a directory, expected a YAML file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path, "read error");
  return parse_yaml_text(buffer.str(), path);
}

std::string format_double_exact(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, result.ptr);
  // Keep a '.' in every float so that YAML 1.1 readers (PyYAML, i.e. Kalibr) see a float:
  // "1" -> "1.0", "1e-05" -> "1.0e-05".
  if (text.find_first_of(".n") == std::string::npos) {
    const std::size_t e = text.find('e');
    if (e == std::string::npos) {
      text += ".0";
    } else {
      text.insert(e, ".0");
    }
  }
  return text;
}

std::string format_flow_sequence(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) text += ", ";
    text += format_double_exact(values[i]);
  }
  return text + "]";
}

std::string yaml_quote(const std::string& text) {
  bool plain = !text.empty() && text.front() != '-' && text.front() != '.';
  for (char c : text) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/' ||
                    c == '.' || c == '-' || c == '+';
    plain = plain && ok;
  }
  const std::string l = lower(text);
  if (l == "true" || l == "false" || l == "yes" || l == "no" || l == "on" || l == "off" ||
      l == "null" || l == "~") {
    plain = false;
  }
  if (plain) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') {
      quoted += '\\';
      quoted += c;
    } else if (c == '\n') {
      quoted += "\\n";
    } else if (c == '\t') {
      quoted += "\\t";
    } else {
      quoted += c;
    }
  }
  return quoted + "\"";
}

}  // namespace geoflow
