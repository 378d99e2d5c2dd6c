// Progress of a run on stderr: a one-line bar redrawn in place (with frames/s) when the stream
// is a terminal, plain periodic lines otherwise (logs, CI), and nothing when disabled.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

#include "system/timing_stats.h"

namespace geoflow {

struct ProgressSnapshot {
  std::size_t frame = 0;       // frames processed so far
  std::size_t keyframes = 0;
  std::size_t points = 0;
  std::size_t losses = 0;      // tracking losses so far
  std::string status;          // the last frame's tracking status
};

class ProgressReporter {
 public:
  enum class Style { kBar, kLines, kSilent };

  // total: frames expected (0 = unknown). Style kBar redraws at most every 100 ms; kLines
  // prints a line every `line_every_s` seconds of wall time and at 10 % steps.
  ProgressReporter(std::size_t total, Style style, std::FILE* stream = stderr, double line_every_s = 10.0);

  // kBar when `stream` is a terminal (isatty), otherwise kLines.
  static Style style_for(std::FILE* stream);

  // Whether update() at `frame` frames would draw: a snapshot costs the map a count of its
  // points, which the caller then makes only when it shows.
  bool due(std::size_t frame) const;
  void update(const ProgressSnapshot& snapshot);
  // Draws the final state and ends the bar's line.
  void finish(const ProgressSnapshot& snapshot);

  // The bar line itself (no carriage return), for tests: "[#####.....]  50/100  50% ...".
  static std::string format_bar(const ProgressSnapshot& s, std::size_t total, double frames_per_second, int width);

 private:
  void draw(const ProgressSnapshot& snapshot, bool final);

  std::size_t total_;
  Style style_;
  std::FILE* stream_;
  double line_every_s_;
  Stopwatch clock_;
  double last_draw_s_ = -1.0;
  int last_decile_ = -1;
  std::size_t last_frame_ = static_cast<std::size_t>(-1);  // the frame of the last line drawn
};

}  // namespace geoflow
