#include "frames/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace vkpick {

std::string format_duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  } else if (s < 3600) {
    const auto t = static_cast<long>(std::lround(s));
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", t / 60, t % 60);
  } else {
    const auto t = static_cast<long>(std::lround(s / 60));
    std::snprintf(buf, sizeof buf, "%ld h %02ld min", t / 60, t % 60);
  }
  return buf;
}

Progress::Mode Progress::mode_for_stderr(bool quiet) {
  if (quiet) return Mode::quiet;
  return ::isatty(STDERR_FILENO) ? Mode::bar : Mode::lines;
}

Progress::Progress(Mode mode, std::uint64_t total)
    : mode_(mode), total_(total), start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

void Progress::frame_done(std::uint64_t k) {
  std::lock_guard lock(mutex_);
  ++done_;
  last_k_ = k;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  // A bar may redraw often; lines go to logs, so at most one a second (and the first and
  // last frames always).
  const double every = mode_ == Mode::bar ? 0.1 : 1.0;
  if (done_ == 1 || done_ == total_ || since >= every) draw();
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (mode_ == Mode::bar && drawn_) std::fputc('\n', stderr);
  drawn_ = false;
}

void Progress::draw() {
  if (mode_ == Mode::quiet) return;
  const auto now = std::chrono::steady_clock::now();
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? double(done_) / elapsed : 0.0;
  const double eta = rate > 0 ? double(total_ - done_) / rate : NAN;
  if (mode_ == Mode::bar) {
    constexpr int kWidth = 30;
    const int filled = total_ ? static_cast<int>(kWidth * done_ / total_) : kWidth;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.append(static_cast<size_t>(kWidth - filled), '.');
    std::fprintf(stderr, "\r[%s] %llu/%llu frames  %.2f frames/s  ETA %s   ", bar.c_str(),
                 static_cast<unsigned long long>(done_), static_cast<unsigned long long>(total_),
                 rate, format_duration(eta).c_str());
  } else {
    std::fprintf(stderr, "vkpick: frame %llu done: %llu/%llu frames, %.2f frames/s, ETA %s\n",
                 static_cast<unsigned long long>(last_k_), static_cast<unsigned long long>(done_),
                 static_cast<unsigned long long>(total_), rate, format_duration(eta).c_str());
  }
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace vkpick
