// A parallel loop over the host's cores, for work on every ray or hit of a large request.
#ifndef VKPICK_HOST_BASE_PARALLEL_H
#define VKPICK_HOST_BASE_PARALLEL_H

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace vkpick {

// Rays (or hits) per thread below which work on each of them stays on one thread: the
// grain of parallel_for for a request's rays and outputs.
inline constexpr std::size_t kParallelRays = std::size_t{1} << 15;

// Runs fn(i) for i in [0, count), split into contiguous blocks over `threads` threads (0:
// std::thread::hardware_concurrency()), each of at least `grain` items (below that,
// starting a thread costs more than it saves). A block stops at its first exception; the
// exception of the earliest block is rethrown, so the error names the lowest failing i,
// as a serial loop's would.
template <class Fn>
void parallel_for(std::size_t count, unsigned threads, const Fn& fn, std::size_t grain = 16) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t workers = std::min<std::size_t>(
      threads, std::max<std::size_t>(1, count / std::max<std::size_t>(grain, 1)));
  if (workers <= 1) {
    for (std::size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(workers);
  pool.reserve(workers);
  for (std::size_t w = 0; w < workers; ++w) {
    const std::size_t begin = count * w / workers, end = count * (w + 1) / workers;
    pool.emplace_back([&, begin, end, w] {
      try {
        for (std::size_t i = begin; i < end; ++i) fn(i);
      } catch (...) {
        errors[w] = std::current_exception();
      }
    });
  }
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace vkpick

#endif  // VKPICK_HOST_BASE_PARALLEL_H
