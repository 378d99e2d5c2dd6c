// Line-oriented text tables (EuRoC CSV, TUM txt): numbered lines without comments, field
// splitting, and number parsing that throws InputError naming the file, line and field.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace geoflow {

struct TextLine {
  int number = 0;    // 1-based line number in the file
  std::string text;  // without the line ending (\n or \r\n) and surrounding blanks
};

// Every non-empty line that does not start with '#'. Missing or unreadable file -> InputError.
std::vector<TextLine> read_text_lines(const std::string& path);

// Splits on `delimiter` (',' for CSV) or, when delimiter is ' ', on runs of blanks/tabs.
// Fields are trimmed.
std::vector<std::string> split_fields(const std::string& text, char delimiter);

// A line quoted in a message: in single quotes, cut to its first 80 characters ("..." after);
// InputError escapes any non-printable byte.
std::string line_excerpt(const std::string& text);

// Whole-field parsing; `what` names the field in the message ("timestamp", "gyro x", ...).
int64_t parse_int64_field(const std::string& field, const std::string& file, int line,
                          const std::string& what);
// Finite doubles only (NaN / inf -> InputError).
double parse_double_field(const std::string& field, const std::string& file, int line,
                          const std::string& what);
// Decimal seconds ("1305031102.175304") to integer nanoseconds, exactly (no double rounding);
// digits past the ninth decimal are rounded half up.
int64_t parse_seconds_to_ns(const std::string& field, const std::string& file, int line,
                            const std::string& what);

// Throws InputError(file, "...", line) unless t_ns > previous_t_ns (strictly increasing:
// out-of-order and duplicate timestamps are both rejected), and unless it is at most a day
// after it (a larger step is a wrong timestamp). `previous_line` 0 = first row.
void check_increasing_timestamp(int64_t t_ns, int64_t previous_t_ns, int previous_line,
                                const std::string& file, int line);

}  // namespace geoflow
