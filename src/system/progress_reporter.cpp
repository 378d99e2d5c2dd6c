#include "system/progress_reporter.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace geoflow {

ProgressReporter::ProgressReporter(std::size_t total, Style style, std::FILE* stream, double line_every_s)
    : total_(total), style_(style), stream_(stream), line_every_s_(line_every_s) {}

ProgressReporter::Style ProgressReporter::style_for(std::FILE* stream) {
  return ::isatty(::fileno(stream)) ? Style::kBar : Style::kLines;
}

std::string ProgressReporter::format_bar(const ProgressSnapshot& s, std::size_t total, double frames_per_second,
                                         int width) {
  std::string bar;
  if (total > 0) {
    const double fraction = std::min(1.0, static_cast<double>(s.frame) / static_cast<double>(total));
    const int filled = static_cast<int>(std::floor(fraction * width));
    bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "] ";
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%zu/%zu %3d%%", s.frame, total, static_cast<int>(std::floor(fraction * 100.0)));
    bar += buffer;
  } else {
    bar = "frame " + std::to_string(s.frame);
  }
  char tail[160];
  std::snprintf(tail, sizeof(tail), "  %.1f frames/s  KF %zu  points %zu  losses %zu  %s", frames_per_second,
                s.keyframes, s.points, s.losses, s.status.c_str());
  return bar + tail;
}

bool ProgressReporter::due(std::size_t frame) const {
  if (style_ == Style::kSilent) return false;
  const double now_s = clock_.elapsed_ms() * 1e-3;
  if (style_ == Style::kBar) return last_draw_s_ < 0.0 || now_s - last_draw_s_ >= 0.1;
  const int decile = total_ > 0 ? static_cast<int>(10 * frame / total_) : -1;
  return last_draw_s_ < 0.0 || now_s - last_draw_s_ >= line_every_s_ || decile != last_decile_;
}

void ProgressReporter::update(const ProgressSnapshot& snapshot) {
  if (due(snapshot.frame)) draw(snapshot, false);
}

void ProgressReporter::finish(const ProgressSnapshot& snapshot) { draw(snapshot, true); }

void ProgressReporter::draw(const ProgressSnapshot& snapshot, bool final) {
  if (style_ == Style::kSilent) return;
  const double now_s = clock_.elapsed_ms() * 1e-3;
  const double fps = now_s > 0.0 ? static_cast<double>(snapshot.frame) / now_s : 0.0;
  if (style_ == Style::kBar) {
    if (!final && last_draw_s_ >= 0.0 && now_s - last_draw_s_ < 0.1) return;
    last_draw_s_ = now_s;
    // \33[2K clears the rest of a longer previous line.
    std::fprintf(stream_, "\r\33[2K%s%s", format_bar(snapshot, total_, fps, 30).c_str(), final ? "\n" : "");
    std::fflush(stream_);
    return;
  }
  const int decile = total_ > 0 ? static_cast<int>(10 * snapshot.frame / total_) : -1;
  const bool time_due = last_draw_s_ < 0.0 || now_s - last_draw_s_ >= line_every_s_;
  const bool step_due = decile != last_decile_;
  if (!final && !time_due && !step_due) return;
  if (final && snapshot.frame == last_frame_) return;  // that line is already there
  last_frame_ = snapshot.frame;
  last_draw_s_ = now_s;
  last_decile_ = decile;
  std::fprintf(stream_, "run: %s\n", format_bar(snapshot, total_, fps, 20).c_str());
  std::fflush(stream_);
}

}  // namespace geoflow
