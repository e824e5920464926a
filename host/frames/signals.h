// SIGINT and SIGTERM as a request to stop: while a StopSignals is alive, the first such
// signal only sets a flag (long work checks it between units it must not cut short, such
// as frames) and prints one line; the handler then resets, so a second signal kills the
// process as usual.
#ifndef VKPICK_HOST_SIGNALS_H
#define VKPICK_HOST_SIGNALS_H

namespace vkpick {

class StopSignals {
 public:
  StopSignals();   // installs the handlers
  ~StopSignals();  // restores the previous ones
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  bool requested() const;
  int signal() const;  // the signal received, 0 if none
};

// "SIGINT", "SIGTERM", or "a signal".
const char* signal_name(int sig);

}  // namespace vkpick

#endif  // VKPICK_HOST_SIGNALS_H
