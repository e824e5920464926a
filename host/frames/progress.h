// Progress of a run of frames on stderr: a bar redrawn in place when stderr is a terminal
// (frames done, frames/s, ETA), plain lines at most once a second otherwise (logs, CI),
// nothing when quiet. Thread-safe: frames finish on the writer thread.
#ifndef VKPICK_HOST_PROGRESS_H
#define VKPICK_HOST_PROGRESS_H

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace vkpick {

class Progress {
 public:
  enum class Mode { quiet, bar, lines };
  // bar when stderr is a terminal, else lines; quiet wins.
  static Mode mode_for_stderr(bool quiet);

  // total: frames this run renders (frames skipped by --resume are not counted).
  Progress(Mode mode, std::uint64_t total);
  void frame_done(std::uint64_t k);
  void finish();  // ends the bar's line

 private:
  void draw();
  Mode mode_;
  std::uint64_t total_, done_ = 0, last_k_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool drawn_ = false;
  std::mutex mutex_;
};

// Seconds as "4.2 s", "3 min 05 s" or "1 h 02 min".
std::string format_duration(double seconds);

}  // namespace vkpick

#endif  // VKPICK_HOST_PROGRESS_H
