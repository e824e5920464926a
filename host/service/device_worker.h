// The one thread that talks to the device. It owns the caster (the scene uploaded once),
// a bounded queue of jobs, and the batching: picks and casts that arrive together go to
// the device in one dispatch per camera view (and one for all arbitrary rays).
//
// Batching: the worker takes every small job queued (up to Limits::max_batch_rays). When
// the previous batch had company, so requests are arriving together, it waits at most
// Limits::batch_window for more before dispatching; an idle service dispatches at once.
// A frame runs alone through the frame executor, tile by tile, and small jobs that arrive
// meanwhile are served between its tiles.
//
// Device failures never hang a request: a lost device answers device_lost for the batch
// and every later job (and shows in status()); out of device memory for a batch of several
// requests retries them one at a time, so only the request that does not fit fails.
#ifndef VKPICK_SERVICE_DEVICE_WORKER_H
#define VKPICK_SERVICE_DEVICE_WORKER_H

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/caster.h"
#include "core/requests.h"
#include "frames/frame_executor.h"
#include "service/limits.h"
#include "service/protocol.h"

namespace vkpick::service {

using Clock = std::chrono::steady_clock;

struct DeviceResult {
  std::vector<gpu::Hit> hits;          // pixels, rays: one per input, in order
  std::uint64_t hit_count = 0;         // frame: pixels with a hit
  std::optional<ServiceError> error;
};

struct DeviceJob {
  enum class Kind { pixels, rays, frame };
  Kind kind = Kind::pixels;
  gpu::View view{};                    // pixels, frame: what validate returned
  PickRequest pick;                    // pixels (validated)
  CastRequest cast;                    // rays (validated)
  // frame: where its hits go; write_rows and commit may throw ServiceError (io_error,
  // exists).
  std::unique_ptr<FrameSink> sink;
  Clock::time_point deadline;
  std::promise<DeviceResult> done;

  std::size_t ray_count() const { return kind == Kind::rays ? cast.rays.size() : pick.pixels.size(); }
};

struct DeviceStatus {
  bool lost = false;
  std::string last_error;              // the latest device failure, empty when none
  std::uint64_t out_of_device_memory = 0, device_errors = 0;
  double busy_s = 0;                   // how long the current dispatch has run, 0 when idle
  std::size_t queued = 0;
  std::uint64_t batches = 0, dispatches = 0, batched_jobs = 0, rays = 0, frames = 0;
  std::size_t largest_batch = 0;       // most jobs in one batch so far
  std::uint32_t validation_messages = 0;
};

class DeviceWorker {
 public:
  DeviceWorker(std::unique_ptr<Caster> caster, const Limits& limits);
  ~DeviceWorker();  // stop()
  DeviceWorker(const DeviceWorker&) = delete;
  DeviceWorker& operator=(const DeviceWorker&) = delete;

  // Queues a job. Its future is ready at once with an error when the queue is full
  // (too_many_requests), the device is lost, or the worker is stopping (shutting_down).
  std::future<DeviceResult> submit(DeviceJob job);

  // Answers everything queued, then ends the thread. Idempotent.
  void stop();

  DeviceStatus status() const;
  const std::string& device_name() const { return device_name_; }

 private:
  using JobPtr = std::unique_ptr<DeviceJob>;
  void run();
  void take_small(std::vector<JobPtr>& batch, std::size_t& rays);
  void run_small(std::vector<JobPtr> batch);
  void dispatch_group(std::vector<JobPtr*>& group);
  void run_frame(JobPtr job);
  void fail(DeviceJob& job, ErrorCode code, const std::string& message);
  // Maps a failed dispatch to the code its requests get, noting device state.
  ErrorCode note_failure(const std::exception& e, std::string& message);

  std::unique_ptr<Caster> caster_;
  const Limits limits_;
  const std::string device_name_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<JobPtr> queue_;
  bool stopping_ = false;
  std::size_t last_batch_jobs_ = 0;
  Clock::time_point last_batch_end_{};

  // Read by status() from other threads.
  std::atomic<bool> lost_{false};
  std::atomic<std::int64_t> busy_since_ns_{0};
  std::atomic<std::uint64_t> batches_{0}, dispatches_{0}, batched_jobs_{0}, rays_{0}, frames_{0};
  std::atomic<std::uint64_t> oom_{0}, device_errors_{0};
  std::atomic<std::size_t> largest_batch_{0};
  std::atomic<std::uint32_t> validation_seen_{0};
  std::string last_error_;  // guarded by mu_

  // A batch's requests joined into one, reused across batches (device thread only).
  PickRequest stage_pick_;
  CastRequest stage_cast_;
  std::vector<gpu::Hit> stage_hits_;

  std::thread thread_;
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_DEVICE_WORKER_H
