// The HTTP server's connection workers with a hard limit. cpp-httplib's own pool queues
// accepted connections without bound; this one serves at most `workers` connections at
// once and hands any more to a small rejection thread, where rejecting() is true so the
// request is answered 503 "overloaded" and the connection closed without reading its
// body. Past `backlog` waiting rejections the accept loop itself waits, and the kernel's
// listen backlog holds (or refuses) further connections: memory stays bounded.
#ifndef VKPICK_SERVICE_TRANSPORT_CONNECTION_POOL_H
#define VKPICK_SERVICE_TRANSPORT_CONNECTION_POOL_H

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "service/transport/httplib_system.h"

namespace vkpick::service {

class ConnectionPool final : public httplib::TaskQueue {
 public:
  ConnectionPool(std::size_t workers, std::size_t backlog);
  ~ConnectionPool() override;
  void enqueue(std::function<void()> fn) override;
  void shutdown() override;  // finishes every accepted connection, then joins

  // True on the thread answering connections past the limit.
  static bool rejecting();
  std::size_t active() const { return active_; }

 private:
  void work(bool reject);
  const std::size_t workers_, backlog_;
  std::mutex mu_;
  std::condition_variable work_cv_, reject_cv_, space_cv_;
  std::deque<std::function<void()>> jobs_, rejects_;
  std::atomic<std::size_t> active_{0};  // accepted and not yet finished, on the workers
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_TRANSPORT_CONNECTION_POOL_H
