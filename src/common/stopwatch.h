// A wall-clock stopwatch on the steady clock, for the stage timings every module reports
// (milliseconds since it started).
#pragma once

#include <chrono>

namespace geoflow {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double elapsed_ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }
  void restart() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace geoflow
