#include <charconv>
#include <string>
#include <system_error>

#include "app/commands.h"

namespace geoflow::app {

CLI::Validator frame_count_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        long long value = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        if (ec == std::errc::result_out_of_range) return "the frame count " + text + " is out of range";
        if (ec != std::errc() || ptr != end || text.empty()) return "expected a whole number of frames, got '" + text + "'";
        if (value < 0) return "the frame count must be >= 0, got " + text;
        return "";
      },
      "FRAMES");
}

}  // namespace geoflow::app
