// A blocking first-in first-out queue between two threads: push never blocks (callers
// bound the number of items by how many buffers they own), pop waits for an item.
#ifndef VKPICK_HOST_WORK_QUEUE_H
#define VKPICK_HOST_WORK_QUEUE_H

#include <condition_variable>
#include <deque>
#include <mutex>

namespace vkpick {

template <typename T>
class WorkQueue {
 public:
  void push(T item) {
    {
      std::lock_guard lock(mutex_);
      items_.push_back(std::move(item));
    }
    ready_.notify_one();
  }
  T pop() {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return !items_.empty(); });
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_WORK_QUEUE_H
