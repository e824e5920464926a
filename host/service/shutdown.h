// Shutdown as one event that signals, the shutdown op and end of input all trigger, and
// that a transport can poll (its descriptor becomes readable) or wait for.
//
// SIGTERM and SIGINT are blocked in every thread and taken by one watcher thread
// (sigtimedwait), so no handler runs in the middle of a dispatch. The first signal
// requests a graceful shutdown (stop accepting, finish what is in flight, exit 0); a
// second one exits at once. SIGHUP is taken by the same thread and calls the hang-up
// handler (a scene reload), on that thread; without one it is ignored.
#ifndef VKPICK_SERVICE_SHUTDOWN_H
#define VKPICK_SERVICE_SHUTDOWN_H

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace vkpick::service {

class Shutdown {
 public:
  Shutdown();
  ~Shutdown();
  Shutdown(const Shutdown&) = delete;
  Shutdown& operator=(const Shutdown&) = delete;

  void request(const std::string& why);  // thread-safe, idempotent
  bool requested() const { return requested_; }
  int fd() const { return fd_; }  // readable once requested
  void wait();

 private:
  std::atomic<bool> requested_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  int fd_ = -1;
};

// Blocks SIGTERM and SIGINT in the calling thread and every thread it starts afterwards
// (call it before starting any), ignores SIGPIPE (a client that hangs up is an error on
// its socket, not the end of the service), and watches for the signals.
class SignalWatcher {
 public:
  explicit SignalWatcher(Shutdown& shutdown);
  ~SignalWatcher();
  SignalWatcher(const SignalWatcher&) = delete;
  SignalWatcher& operator=(const SignalWatcher&) = delete;

  // What SIGHUP does from now on (thread-safe; empty: nothing).
  void on_hangup(std::function<void()> handler);

 private:
  std::mutex hangup_mu_;
  std::function<void()> hangup_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_SHUTDOWN_H
