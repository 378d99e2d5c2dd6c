#include "common/error.h"

namespace geoflow {
namespace {
std::string format_input_error(const std::string& file, const std::string& message, int line) {
  std::string where = file.empty() ? std::string("<input>") : file;
  if (line > 0) where += ":" + std::to_string(line);
  return where + ": " + message;
}
}  // namespace

InputError::InputError(const std::string& file, const std::string& message, int line)
    : Error(format_input_error(file, message, line)), file_(file), message_(message), line_(line) {}

}  // namespace geoflow
