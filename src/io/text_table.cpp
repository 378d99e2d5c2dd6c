#include "io/text_table.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "common/error.h"

namespace geoflow {
namespace {

std::string trim(const std::string& s) {
  const char* blanks = " \t\r\n";
  const std::size_t b = s.find_first_not_of(blanks);
  if (b == std::string::npos) return "";
  const std::size_t e = s.find_last_not_of(blanks);
  return s.substr(b, e - b + 1);
}

std::string quoted(const std::string& field) { return "'" + field + "'"; }

}  // namespace

std::string line_excerpt(const std::string& text) {
  constexpr std::size_t kMax = 80;
  return quoted(text.size() <= kMax ? text : text.substr(0, kMax) + "...");
}

std::vector<TextLine> read_text_lines(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, "file not found");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file for reading");
  std::vector<TextLine> lines;
  std::string raw;
  int number = 0;
  while (std::getline(in, raw)) {
    ++number;
    std::string text = trim(raw);
    if (number == 1 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text = trim(text.substr(3));
    if (text.empty() || text[0] == '#') continue;
    lines.push_back({number, std::move(text)});
  }
  if (in.bad()) throw InputError(path, "read error", number);
  return lines;
}

std::vector<std::string> split_fields(const std::string& text, char delimiter) {
  std::vector<std::string> fields;
  if (delimiter == ' ') {
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
      if (i >= text.size()) break;
      std::size_t j = i;
      while (j < text.size() && text[j] != ' ' && text[j] != '\t') ++j;
      fields.push_back(text.substr(i, j - i));
      i = j;
    }
    return fields;
  }
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = text.find(delimiter, start);
    fields.push_back(trim(text.substr(start, pos == std::string::npos ? std::string::npos : pos - start)));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  return fields;
}

int64_t parse_int64_field(const std::string& field, const std::string& file, int line,
                          const std::string& what) {
  const char* begin = field.data();
  const char* end = field.data() + field.size();
  if (begin != end && *begin == '+') ++begin;
  int64_t value = 0;
  const auto result = std::from_chars(begin, end, value);
  if (result.ec == std::errc::result_out_of_range) {
    throw InputError(file, what + " out of range: " + quoted(field), line);
  }
  if (result.ec != std::errc() || result.ptr != end || begin == end) {
    throw InputError(file, "expected an integer " + what + ", got " + quoted(field), line);
  }
  return value;
}

double parse_double_field(const std::string& field, const std::string& file, int line,
                          const std::string& what) {
  const char* begin = field.data();
  const char* end = field.data() + field.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0.0;
  const auto result = std::from_chars(begin, end, value);
  if (result.ec == std::errc::result_out_of_range) {
    throw InputError(file, what + " out of range: " + quoted(field), line);
  }
  if (result.ec != std::errc() || result.ptr != end || begin == end) {
    throw InputError(file, "expected a number for " + what + ", got " + quoted(field), line);
  }
  if (!std::isfinite(value)) throw InputError(file, what + " is not finite: " + quoted(field), line);
  return value;
}

int64_t parse_seconds_to_ns(const std::string& field, const std::string& file, int line,
                            const std::string& what) {
  const auto bad = [&]() {
    return InputError(file, "expected a time in seconds for " + what + ", got " + quoted(field), line);
  };
  if (field.find_first_of("eE") != std::string::npos) {
    // Exponent notation: no exact decimal path; go through double (ns resolution suffices).
    const double seconds = parse_double_field(field, file, line, what);
    if (std::abs(seconds) > 9.2e9) throw InputError(file, what + " out of range: " + quoted(field), line);
    return std::llround(seconds * 1e9);
  }
  std::size_t i = 0;
  bool negative = false;
  if (i < field.size() && (field[i] == '-' || field[i] == '+')) negative = field[i++] == '-';
  const std::size_t int_begin = i;
  while (i < field.size() && std::isdigit(static_cast<unsigned char>(field[i]))) ++i;
  const std::size_t int_end = i;
  std::string fraction;
  if (i < field.size() && field[i] == '.') {
    ++i;
    const std::size_t frac_begin = i;
    while (i < field.size() && std::isdigit(static_cast<unsigned char>(field[i]))) ++i;
    fraction = field.substr(frac_begin, i - frac_begin);
  }
  if (i != field.size() || (int_end == int_begin && fraction.empty())) throw bad();
  const std::string integer = field.substr(int_begin, int_end - int_begin);
  if (integer.size() > 10) throw InputError(file, what + " out of range: " + quoted(field), line);
  int64_t seconds = 0;  // at most 10 digits: fits
  for (char c : integer) seconds = seconds * 10 + (c - '0');
  int64_t frac_ns = 0;
  for (std::size_t k = 0; k < 9; ++k) {
    frac_ns = frac_ns * 10 + (k < fraction.size() ? fraction[k] - '0' : 0);
  }
  if (fraction.size() > 9 && fraction[9] >= '5') ++frac_ns;  // round half up at 1 ns
  // 10 digits reach 9999999999 s, past int64's 9223372036.854775807 s: the multiplication
  // overflowed (UB; found by fuzz_tum_lists) and gave a wrapped timestamp.
  constexpr int64_t kMaxNs = std::numeric_limits<int64_t>::max();
  if (seconds > (kMaxNs - frac_ns) / 1'000'000'000LL) {
    throw InputError(file, what + " out of range (more than 9223372036 s): " + quoted(field), line);
  }
  const int64_t ns = seconds * 1'000'000'000LL + frac_ns;
  return negative ? -ns : ns;
}

void check_increasing_timestamp(int64_t t_ns, int64_t previous_t_ns, int previous_line,
                                const std::string& file, int line) {
  if (previous_line <= 0) return;
  // A recording does not pause for a day between two rows: such a step is a wrong timestamp
  // (a typo, another unit), and whatever came after it would be tracked across the "gap".
  constexpr int64_t kMaxStepNs = 86'400'000'000'000;
  if (t_ns > previous_t_ns && t_ns - previous_t_ns > kMaxStepNs) {
    throw InputError(file,
                     "timestamp " + std::to_string(t_ns) + " ns is " +
                         std::to_string((t_ns - previous_t_ns) / 1'000'000'000) + " s after " +
                         std::to_string(previous_t_ns) + " ns of line " + std::to_string(previous_line) +
                         " (more than a day): a wrong timestamp",
                     line);
  }
  if (t_ns > previous_t_ns) return;
  const std::string kind = t_ns == previous_t_ns ? "duplicate timestamp " : "timestamp out of order: ";
  throw InputError(file,
                   kind + std::to_string(t_ns) + " ns is not after " + std::to_string(previous_t_ns) +
                       " ns of line " + std::to_string(previous_line),
                   line);
}

}  // namespace geoflow
