#include "service/shutdown.h"

#include <signal.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iostream>

#include "base/errors.h"

namespace vkpick::service {

Shutdown::Shutdown() {
  fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (fd_ < 0) throw RuntimeFailure(std::string("eventfd: ") + std::strerror(errno));
}

Shutdown::~Shutdown() {
  ::close(fd_);
}

void Shutdown::request(const std::string& why) {
  {
    std::lock_guard lk(mu_);
    if (requested_.exchange(true)) return;
  }
  std::cerr << "vkpick serve: shutting down (" << why << "): finishing requests in flight\n";
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(fd_, &one, sizeof one);
  cv_.notify_all();
}

void Shutdown::wait() {
  std::unique_lock lk(mu_);
  cv_.wait(lk, [&] { return requested_.load(); });
}

namespace {

sigset_t shutdown_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}

}  // namespace

SignalWatcher::SignalWatcher(Shutdown& shutdown) {
  const sigset_t set = shutdown_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  thread_ = std::thread([this, &shutdown, set] {
    const timespec tick{0, 100'000'000};
    int seen = 0;
    while (!stop_) {
      const int sig = ::sigtimedwait(&set, nullptr, &tick);
      if (sig < 0) continue;  // timeout or EINTR: look at stop_ again
      if (sig == SIGHUP) {
        std::function<void()> h;
        {
          std::lock_guard lk(hangup_mu_);
          h = hangup_;
        }
        if (h) h();
        continue;
      }
      if (++seen > 1) {
        std::cerr << "vkpick serve: second " << ::strsignal(sig) << ": exiting now\n";
        std::_Exit(128 + sig);
      }
      shutdown.request(::strsignal(sig));
    }
  });
}

void SignalWatcher::on_hangup(std::function<void()> handler) {
  std::lock_guard lk(hangup_mu_);
  hangup_ = std::move(handler);
}

SignalWatcher::~SignalWatcher() {
  stop_ = true;
  thread_.join();
}

}  // namespace vkpick::service
