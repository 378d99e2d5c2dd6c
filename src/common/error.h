// Error types shared by every module: what went wrong, and in which input file and line.
// Readers throw InputError; the command-line program turns any Error into a message and exit 1.
#pragma once

#include <stdexcept>
#include <string>

namespace geoflow {

// Any failure the system reports to the user (bad configuration, failed solve, ...).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `text` with every byte that is not printable ASCII or part of valid UTF-8 (control
// characters, binary garbage) written as \xNN.
std::string printable_text(const std::string& text);

// A problem with one input file. what() reads "FILE:LINE: MESSAGE" (":LINE" only when known).
// Non-printable bytes in the file name or message are escaped (printable_text).
class InputError : public Error {
 public:
  InputError(const std::string& file, const std::string& message, int line = 0);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  std::string message_;
  int line_;
};

}  // namespace geoflow
