// The one thread that talks to the device. It owns the caster (the scene uploaded once),
// a bounded queue of jobs, and the batching: picks and casts that arrive together go to
// the device in one dispatch per camera view (and one for all arbitrary rays).
//
// Batching: the worker takes every small job queued (up to Limits::max_batch_rays). When
// the previous batch had company, so requests are arriving together, it waits at most
// Limits::batch_window for more before dispatching; an idle service dispatches at once.
// Only requests of one HitsSpec share a dispatch (a cast answers one query for all its
// rays): a batch is grouped by view and by spec, and Limits::max_batch_rays bounds its
// hits (a list's rays count their slots).
// A frame runs alone through the frame executor, tile by tile, and small jobs that arrive
// meanwhile are served between its tiles; a selection runs alone the same way, through its
// executor, chunk by chunk.
//
// A moving scene (a glTF animation) is cast at each job's scene_time: the worker moves the
// caster there (SceneMover) before the job's dispatch, and again after the small jobs it
// served between a frame's or a selection's pieces; only jobs of one time share a
// dispatch. A caster made again after a loss starts at time 0 and is moved the same way.
//
// Device failures never hang a request: a lost device answers device_lost for the batch
// in flight, then the worker recovers: it drops the lost caster, makes a new one with the
// factory (a new device, the scene uploaded again from the host's copy) and checks it
// with one probe ray. Jobs arriving meanwhile wait in the queue; one whose deadline passes
// while the device is recovering is answered device_lost (503). A failed attempt is tried
// again after a backoff (Limits::recovery_backoff, doubling); after
// Limits::recovery_attempts failed attempts in a row the worker gives up: every job is
// answered device_lost and on_give_up is called (the service then exits, so that a
// supervisor starts it again). Out of device memory for a batch of several requests
// retries them one at a time, so only the request that does not fit fails.
#ifndef VKPICK_SERVICE_DEVICE_WORKER_H
#define VKPICK_SERVICE_DEVICE_WORKER_H

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "cast/caster.h"
#include "frames/frame_executor.h"
#include "requests/executors.h"
#include "requests/requests.h"
#include "service/limits.h"
#include "service/protocol.h"

namespace vkpick::service {

using Clock = std::chrono::steady_clock;

// A frame's count of pixels with a hit.
struct FrameHits {
  std::uint64_t hits = 0;
};

// What a job's dispatch gives: a pick's or a cast's hits (query().slots per pixel or ray,
// in order), a selection, a frame's count; or why it failed.
struct DeviceResult {
  std::variant<std::vector<gpu::Hit>, Selection, FrameHits, ServiceError> value;
  const ServiceError* error() const { return std::get_if<ServiceError>(&value); }
};

// The device's part of each operation that casts, as validate left it.
struct PixelsJob {  // a pick
  gpu::View view{};
  PickRequest pick;
};
struct RaysJob {  // a cast
  CastRequest cast;
};
struct SelectJob {  // a selection, with the area validate returned
  SelectRequest select;
  SelectArea area{};
  std::span<const std::uint32_t> triangle_object;  // the scene's mesh's
};
struct FrameJob {  // a frame file or an image's pictures
  gpu::View view{};
  // Where its hits go; write_rows and commit may throw ServiceError (io_error, exists).
  std::unique_ptr<FrameSink> sink;
};

struct DeviceJob {
  std::variant<PixelsJob, RaysJob, SelectJob, FrameJob> work;
  Clock::time_point deadline;
  // A moving scene's time for this job (its request's "time"); unused for a static scene.
  double scene_time = 0;
  std::promise<DeviceResult> done;

  // Picks and casts: their pixels or rays, what each answers, and the hits their answer
  // takes (a list's rays take several): what a batch is bounded by.
  std::size_t ray_count() const;
  const HitsSpec& hits_spec() const;
  std::size_t hit_count() const { return ray_count() * hits_spec().query().slots; }
  // Frames and selections run alone, in pieces; picks and casts are batched together.
  bool alone() const {
    return std::holds_alternative<SelectJob>(work) || std::holds_alternative<FrameJob>(work);
  }
};

// ok: answering; recovering: the device was lost and a new one is being made; failed:
// recovery gave up (or the worker stopped while recovering), every job gets device_lost.
enum class DeviceState { ok, recovering, failed };

struct DeviceStatus {
  DeviceState state = DeviceState::ok;
  bool lost = false;                    // state != ok
  std::uint64_t recoveries = 0;         // devices made again after a loss
  std::uint64_t failed_recoveries = 0;  // attempts that failed
  std::string last_error;               // the latest device failure, empty when none
  std::uint64_t out_of_device_memory = 0, device_errors = 0;
  double busy_s = 0;  // how long the current dispatch has run, 0 when idle
  std::size_t queued = 0;
  std::uint64_t batches = 0, dispatches = 0, batched_jobs = 0, rays = 0, frames = 0;
  std::size_t largest_batch = 0;  // most jobs in one batch so far
  std::uint32_t validation_messages = 0;
  // Milliseconds the current device's scene took to build its BVH when it was made (0 when
  // it was uploaded from the host's copy, or is no BVH); -1 when it is not known.
  double scene_build_ms = -1;
};

// Makes a caster: a device with the scene on it (a moving scene at time 0). Throws when it
// cannot.
using CasterFactory = std::function<std::unique_ptr<Caster>()>;
// Moves a caster of a moving scene to time tau (move_scene_to); empty for a static scene.
using SceneMover = std::function<void(Caster&, double tau)>;

class DeviceWorker {
 public:
  // Makes the first caster at once (its errors propagate); on_give_up runs on the
  // worker's thread when recovery gives up.
  DeviceWorker(CasterFactory factory, const Limits& limits, std::function<void()> on_give_up = {},
               SceneMover mover = {});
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
  // A job that runs alone (alone()), in pieces: a selection chunk by chunk, a frame tile
  // by tile.
  void run_alone(JobPtr job);
  void run_select(DeviceJob& job, SelectJob& select);
  void run_frame(DeviceJob& job, FrameJob& frame);
  // Between the pieces of a job that runs alone: its deadline, then the small jobs that
  // queued up behind it. Throws ServiceError to abandon it.
  void between_pieces(const DeviceJob& job, const std::string& timeout_message);
  // Runs `work` for a job that runs alone (a frame, a selection) once the device is up and
  // the job's deadline not past; fails the job and returns false when it throws.
  bool run_pieces(DeviceJob& job, const std::function<void()>& work);
  void fail(DeviceJob& job, ErrorCode code, const std::string& message);
  // Maps a failed dispatch to the code its requests get, noting device state.
  ErrorCode note_failure(const std::exception& e, std::string& message);
  // Makes the caster again after a loss (see above); returns when it works, gave up, or
  // the worker is stopping.
  void recover();
  // Answers device_lost to queued jobs past their deadline (mu_ held).
  void expire_queued_locked(const std::string& why);
  bool device_ok() const { return state_ == DeviceState::ok; }
  // A moving scene's caster moved to time tau (nothing when it is there, or the scene is
  // static). After a failure the next call moves it again.
  void at(double tau);

  CasterFactory factory_;
  SceneMover mover_;
  double at_ = 0;  // the time the caster's scene is at (device thread; NaN: unknown)
  std::function<void()> on_give_up_;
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
  std::atomic<DeviceState> state_{DeviceState::ok};
  std::atomic<std::uint64_t> recoveries_{0}, failed_recoveries_{0};
  std::atomic<double> scene_build_ms_{-1};
  void note_scene();                   // scene_build_ms_ of caster_
  std::uint32_t validation_base_ = 0;  // messages of casters already dropped (device thread)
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
