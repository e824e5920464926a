#include "service/transport/connection_pool.h"

namespace vkpick::service {

namespace {
thread_local bool t_rejecting = false;
}  // namespace

bool ConnectionPool::rejecting() {
  return t_rejecting;
}

ConnectionPool::ConnectionPool(std::size_t workers, std::size_t backlog)
    : workers_(workers), backlog_(backlog) {
  threads_.reserve(workers + 1);
  for (std::size_t i = 0; i < workers; ++i) threads_.emplace_back([this] { work(false); });
  threads_.emplace_back([this] { work(true); });
}

ConnectionPool::~ConnectionPool() {
  shutdown();
}

void ConnectionPool::enqueue(std::function<void()> fn) {
  std::unique_lock lk(mu_);
  if (active_ < workers_) {
    ++active_;
    jobs_.push_back(std::move(fn));
    work_cv_.notify_one();
    return;
  }
  space_cv_.wait(lk, [&] { return rejects_.size() < backlog_ || stopping_; });
  rejects_.push_back(std::move(fn));
  reject_cv_.notify_one();
}

void ConnectionPool::work(bool reject) {
  t_rejecting = reject;
  auto& queue = reject ? rejects_ : jobs_;
  auto& cv = reject ? reject_cv_ : work_cv_;
  while (true) {
    std::function<void()> fn;
    {
      std::unique_lock lk(mu_);
      cv.wait(lk, [&] { return !queue.empty() || stopping_; });
      if (queue.empty()) return;
      fn = std::move(queue.front());
      queue.pop_front();
      if (reject) space_cv_.notify_one();
    }
    fn();
    if (!reject) --active_;
  }
}

void ConnectionPool::shutdown() {
  {
    std::lock_guard lk(mu_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  work_cv_.notify_all();
  reject_cv_.notify_all();
  space_cv_.notify_all();
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

}  // namespace vkpick::service
