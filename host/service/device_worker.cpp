#include "service/device_worker.h"

#include <algorithm>
#include <cstring>
#include <iostream>
#include <limits>
#include <new>

#include "cast/engine_client.h"
#include "requests/executors.h"

namespace vkpick::service {

namespace {

// Pixels per frame tile (whole rows): about 4 MiB of hits, small enough that picks queued
// behind a frame wait for one tile, not the whole frame.
constexpr std::uint64_t kFrameTile = 1u << 18;
// A batch only waits for company when the previous one, this recent, had some.
constexpr auto kCompanyMemory = std::chrono::milliseconds(20);

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

bool same_view(const gpu::View& a, const gpu::View& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_spec(const HitsSpec& a, const HitsSpec& b) {
  return a.mode == b.mode && (a.mode != HitsSpec::Mode::first_k || a.k == b.k) &&
         (a.mode != HitsSpec::Mode::all || a.max_hits == b.max_hits);
}

// Whether two small jobs share a dispatch: picks of one view, or casts, of one HitsSpec
// (and one time of a moving scene).
bool same_dispatch(const DeviceJob& a, const DeviceJob& b, bool moves) {
  if (a.work.index() != b.work.index() || !same_spec(a.hits_spec(), b.hits_spec())) return false;
  const auto* pixels = std::get_if<PixelsJob>(&a.work);
  return (!pixels || same_view(pixels->view, std::get<PixelsJob>(b.work).view)) &&
         (!moves || a.scene_time == b.scene_time);
}

}  // namespace

std::size_t DeviceJob::ray_count() const {
  return std::visit(
      [](const auto& w) -> std::size_t {
        using W = std::decay_t<decltype(w)>;
        if constexpr (std::is_same_v<W, PixelsJob>) return w.pick.pixels.size();
        if constexpr (std::is_same_v<W, RaysJob>) return w.cast.rays.size();
        return 0;  // frames and selections are cast in pieces of their own
      },
      work);
}

const HitsSpec& DeviceJob::hits_spec() const {
  static const HitsSpec nearest;
  if (const auto* w = std::get_if<PixelsJob>(&work)) return w->pick.hits;
  if (const auto* w = std::get_if<RaysJob>(&work)) return w->cast.hits;
  return nearest;
}

DeviceWorker::DeviceWorker(CasterFactory factory, const Limits& limits,
                           std::function<void()> on_give_up, SceneMover mover)
    : factory_(std::move(factory)),
      mover_(std::move(mover)),
      on_give_up_(std::move(on_give_up)),
      caster_(factory_()),
      limits_(limits),
      device_name_(caster_->describe()) {
  note_scene();
  thread_ = std::thread([this] { run(); });
}

void DeviceWorker::at(double tau) {
  if (!mover_ || tau == at_) return;
  at_ = std::numeric_limits<double>::quiet_NaN();
  mover_(*caster_, tau);
  at_ = tau;
}

void DeviceWorker::note_scene() {
  const std::optional<VkpSceneStats> stats = caster_->scene_stats();
  scene_build_ms_ = stats ? stats->build_ms : -1.0;
}

DeviceWorker::~DeviceWorker() {
  stop();
}

void DeviceWorker::stop() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::future<DeviceResult> DeviceWorker::submit(DeviceJob job) {
  std::future<DeviceResult> f = job.done.get_future();
  {
    std::lock_guard lk(mu_);
    if (stopping_) {
      fail(job, ErrorCode::shutting_down, "the service is shutting down");
    } else if (state_ == DeviceState::failed) {
      fail(job, ErrorCode::device_lost,
           "the Vulkan device was lost and could not be made again: " + last_error_);
    } else if (queue_.size() >= limits_.max_pending) {
      fail(job, ErrorCode::too_many_requests,
           std::to_string(queue_.size()) +
               " requests are already waiting for the device (--max-pending)");
    } else {
      queue_.push_back(std::make_unique<DeviceJob>(std::move(job)));
      cv_.notify_one();
      return f;
    }
  }
  return f;
}

void DeviceWorker::fail(DeviceJob& job, ErrorCode code, const std::string& message) {
  job.done.set_value(DeviceResult{ServiceError(code, message)});
}

DeviceStatus DeviceWorker::status() const {
  DeviceStatus s;
  {
    std::lock_guard lk(mu_);
    s.queued = queue_.size();
    s.last_error = last_error_;
  }
  s.state = state_;
  s.lost = s.state != DeviceState::ok;
  s.recoveries = recoveries_;
  s.failed_recoveries = failed_recoveries_;
  s.out_of_device_memory = oom_;
  s.device_errors = device_errors_;
  if (const std::int64_t since = busy_since_ns_; since != 0)
    s.busy_s = double(now_ns() - since) * 1e-9;
  s.batches = batches_;
  s.dispatches = dispatches_;
  s.batched_jobs = batched_jobs_;
  s.rays = rays_;
  s.frames = frames_;
  s.largest_batch = largest_batch_;
  s.validation_messages = validation_seen_;
  s.scene_build_ms = scene_build_ms_;
  return s;
}

void DeviceWorker::take_small(std::vector<JobPtr>& batch, std::size_t& rays) {
  for (auto it = queue_.begin(); it != queue_.end();) {
    DeviceJob& job = **it;
    if (job.alone()) {
      ++it;
      continue;
    }
    if (!batch.empty() && rays + job.hit_count() > limits_.max_batch_rays) break;
    rays += job.hit_count();
    batch.push_back(std::move(*it));
    it = queue_.erase(it);
  }
}

void DeviceWorker::run() {
  while (true) {
    std::vector<JobPtr> batch;
    JobPtr alone;
    {
      std::unique_lock lk(mu_);
      cv_.wait(lk, [&] { return !queue_.empty() || stopping_; });
      if (queue_.empty()) return;  // stopping, and everything is answered
      if (queue_.front()->alone()) {
        alone = std::move(queue_.front());
        queue_.pop_front();
      } else {
        std::size_t rays = 0;
        take_small(batch, rays);
        const bool company =
            last_batch_jobs_ > 1 && Clock::now() - last_batch_end_ < kCompanyMemory;
        if (company && limits_.batch_window.count() > 0 && !stopping_) {
          const auto until = Clock::now() + limits_.batch_window;
          while (rays < limits_.max_batch_rays &&
                 cv_.wait_until(lk, until, [&] { return stopping_ || queue_.size() > 0; })) {
            const std::size_t before = batch.size();
            take_small(batch, rays);
            if (batch.size() == before || stopping_)
              break;  // only a frame or selection is waiting, or stop
          }
        }
      }
    }
    if (alone) {
      run_alone(std::move(alone));
    } else {
      run_small(std::move(batch));
    }
    if (state_ == DeviceState::recovering) recover();
  }
}

void DeviceWorker::expire_queued_locked(const std::string& why) {
  const auto now = Clock::now();
  for (auto it = queue_.begin(); it != queue_.end();) {
    if (now > (*it)->deadline) {
      fail(**it, ErrorCode::device_lost, why);
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
}

void DeviceWorker::recover() {
  validation_base_ += caster_ ? caster_->validation_messages() : 0;
  caster_.reset();  // the lost device goes first
  auto backoff = limits_.recovery_backoff;
  const std::string waiting = "the Vulkan device was lost and is being made again; retry later";
  for (unsigned attempt = 1; attempt <= limits_.recovery_attempts; ++attempt) {
    if (attempt > 1) {
      std::unique_lock lk(mu_);
      const auto until = Clock::now() + backoff;
      while (!stopping_ && Clock::now() < until) {
        expire_queued_locked(waiting);
        cv_.wait_until(lk, std::min(until, Clock::now() + std::chrono::milliseconds(20)));
      }
      backoff = std::min<std::chrono::milliseconds>(backoff * 2, std::chrono::seconds(5));
    }
    if (stopping_) break;
    std::cerr << "vkpick serve: device: recovering, attempt " << attempt << " of "
              << limits_.recovery_attempts << "\n";
    try {
      std::unique_ptr<Caster> fresh = factory_();
      // One ray, so that a device that cannot dispatch does not count as recovered.
      gpu::Ray probe{};
      probe.direction = glm::vec4(0.0f, 0.0f, 1.0f, 1.0f);  // tmin 0, tmax 1
      gpu::Hit hit{};
      ++dispatches_;
      fresh->cast_rays(std::span<const gpu::Ray>(&probe, 1), std::span<gpu::Hit>(&hit, 1));
      caster_ = std::move(fresh);
      at_ = 0;  // a factory makes a moving scene at time 0
      note_scene();
      ++recoveries_;
      state_ = DeviceState::ok;
      std::cerr << "vkpick serve: device: recovered on " << caster_->describe() << "\n";
      return;
    } catch (const std::exception& e) {
      ++failed_recoveries_;
      {
        std::lock_guard lk(mu_);
        last_error_ =
            std::string("recovery attempt ") + std::to_string(attempt) + " failed: " + e.what();
      }
      std::cerr << "vkpick serve: device: recovery attempt " << attempt << " failed: " << e.what()
                << "\n";
    }
  }
  state_ = DeviceState::failed;
  {
    std::lock_guard lk(mu_);
    for (JobPtr& job : queue_)
      fail(*job, ErrorCode::device_lost,
           "the Vulkan device was lost and could not be made again: " + last_error_);
    queue_.clear();
  }
  if (!stopping_) {
    std::cerr << "vkpick serve: device: gave up after " << limits_.recovery_attempts
              << " failed recovery attempts\n";
    if (on_give_up_) on_give_up_();
  }
}

ErrorCode DeviceWorker::note_failure(const std::exception& e, std::string& message) {
  message = e.what();
  ErrorCode code = ErrorCode::device_error;
  if (const auto* engine = dynamic_cast<const EngineError*>(&e)) {
    switch (engine->status) {
      case VKP_DEVICE_LOST: code = ErrorCode::device_lost; break;
      case VKP_OUT_OF_DEVICE_MEMORY: code = ErrorCode::out_of_device_memory; break;
      case VKP_TOO_LARGE: code = ErrorCode::too_large; break;
      case VKP_TIMEOUT: code = ErrorCode::timeout; break;
      default: code = ErrorCode::device_error; break;
    }
  } else if (dynamic_cast<const std::bad_alloc*>(&e)) {
    code = ErrorCode::internal;
    message = "out of host memory";
  }
  if (code == ErrorCode::device_lost && state_ == DeviceState::ok) state_ = DeviceState::recovering;
  if (code == ErrorCode::out_of_device_memory) ++oom_;
  if (code != ErrorCode::too_large) ++device_errors_;
  {
    std::lock_guard lk(mu_);
    last_error_ = message;
  }
  std::cerr << "vkpick serve: device: " << code_name(code) << ": " << message << "\n";
  return code;
}

void DeviceWorker::run_small(std::vector<JobPtr> batch) {
  const auto now = Clock::now();
  std::vector<JobPtr> live;
  for (JobPtr& job : batch) {
    if (now > job->deadline) {
      fail(*job, ErrorCode::timeout,
           "waited for the device past the per-request time (--request-timeout-ms)");
    } else {
      live.push_back(std::move(job));
    }
  }
  if (live.empty()) return;
  ++batches_;
  batched_jobs_ += live.size();
  std::size_t largest = largest_batch_;
  while (live.size() > largest && !largest_batch_.compare_exchange_weak(largest, live.size())) {
  }
  // One dispatch per distinct view (picks at one time of one camera) and HitsSpec, one per
  // HitsSpec for all rays.
  std::vector<std::vector<JobPtr*>> groups;
  for (JobPtr& job : live) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const std::vector<JobPtr*>& g) {
      return same_dispatch(**g.front(), *job, bool(mover_));
    });
    if (it == groups.end()) {
      groups.push_back({&job});
    } else {
      it->push_back(&job);
    }
  }
  for (auto& group : groups) dispatch_group(group);
  std::lock_guard lk(mu_);
  last_batch_jobs_ = live.size();
  last_batch_end_ = Clock::now();
}

void DeviceWorker::dispatch_group(std::vector<JobPtr*>& group) {
  if (!device_ok()) {
    for (JobPtr* job : group)
      fail(**job, ErrorCode::device_lost, "the Vulkan device was lost: " + status().last_error);
    return;
  }
  const DeviceJob& first = **group.front();
  const bool rays = std::holds_alternative<RaysJob>(first.work);
  const HitsSpec spec = first.hits_spec();
  std::size_t total = 0, total_hits = 0;
  for (JobPtr* job : group) {
    total += (*job)->ray_count();
    total_hits += (*job)->hit_count();
  }
  try {
    stage_hits_.resize(total_hits);
    stage_cast_.hits = spec;
    stage_pick_.hits = spec;
    std::vector<gpu::Ray>& staged_rays = stage_cast_.rays;
    std::vector<glm::uvec2>& staged_pixels = stage_pick_.pixels;
    if (rays) {
      staged_rays.clear();
      for (JobPtr* job : group) {
        const std::vector<gpu::Ray>& r = std::get<RaysJob>((*job)->work).cast.rays;
        staged_rays.insert(staged_rays.end(), r.begin(), r.end());
      }
    } else {
      staged_pixels.clear();
      for (JobPtr* job : group) {
        const std::vector<glm::uvec2>& p = std::get<PixelsJob>((*job)->work).pick.pixels;
        staged_pixels.insert(staged_pixels.end(), p.begin(), p.end());
      }
    }
    if (total > 0) {
      at(first.scene_time);
      busy_since_ns_ = now_ns();
      ++dispatches_;
      if (rays) {
        execute(*caster_, stage_cast_, stage_hits_);
      } else {
        execute(*caster_, std::get<PixelsJob>(first.work).view, stage_pick_, stage_hits_);
      }
      busy_since_ns_ = 0;
      rays_ += total;
    }
  } catch (const std::exception& e) {
    busy_since_ns_ = 0;
    std::string message;
    const ErrorCode code = note_failure(e, message);
    if (code == ErrorCode::out_of_device_memory && group.size() > 1) {
      // Together they did not fit; alone most of them may.
      for (JobPtr* job : group) {
        std::vector<JobPtr*> alone{job};
        dispatch_group(alone);
      }
      return;
    }
    for (JobPtr* job : group) fail(**job, code, message);
    return;
  }
  if (const std::uint32_t v = validation_base_ + caster_->validation_messages();
      v != validation_seen_) {
    std::cerr << "vkpick serve: Vulkan validation reported " << (v - validation_seen_)
              << " more message(s)\n";
    validation_seen_ = v;
  }
  std::size_t offset = 0;
  for (JobPtr* job : group) {
    const std::size_t n = (*job)->hit_count();
    std::vector<gpu::Hit> hits(stage_hits_.begin() + static_cast<std::ptrdiff_t>(offset),
                               stage_hits_.begin() + static_cast<std::ptrdiff_t>(offset + n));
    offset += n;
    (*job)->done.set_value(DeviceResult{std::move(hits)});
  }
}

void DeviceWorker::between_pieces(const DeviceJob& job, const std::string& timeout_message) {
  if (Clock::now() > job.deadline) throw ServiceError(ErrorCode::timeout, timeout_message);
  // Serve picks and casts that queued up behind it.
  std::vector<JobPtr> waiting;
  {
    std::lock_guard lk(mu_);
    std::size_t rays = 0;
    take_small(waiting, rays);
  }
  if (!waiting.empty()) run_small(std::move(waiting));
  if (!device_ok())
    throw ServiceError(ErrorCode::device_lost,
                       "the Vulkan device was lost: " + status().last_error);
  at(job.scene_time);  // they may have moved the scene to their own times
  busy_since_ns_ = now_ns();
}

bool DeviceWorker::run_pieces(DeviceJob& job, const std::function<void()>& work) {
  if (!device_ok()) {
    fail(job, ErrorCode::device_lost, "the Vulkan device was lost: " + status().last_error);
    return false;
  }
  if (Clock::now() > job.deadline) {
    fail(job, ErrorCode::timeout,
         "waited for the device past the per-request time (--request-timeout-ms)");
    return false;
  }
  try {
    at(job.scene_time);
    busy_since_ns_ = now_ns();
    work();
    return true;
  } catch (const ServiceError& e) {
    busy_since_ns_ = 0;
    fail(job, e.code, e.what());
  } catch (const std::exception& e) {
    busy_since_ns_ = 0;
    std::string message;
    const ErrorCode code = note_failure(e, message);
    fail(job, code, message);
  }
  return false;
}

void DeviceWorker::run_alone(JobPtr job) {
  std::visit(
      [&](auto& work) {
        using W = std::decay_t<decltype(work)>;
        if constexpr (std::is_same_v<W, SelectJob>) run_select(*job, work);
        if constexpr (std::is_same_v<W, FrameJob>) run_frame(*job, work);
      },
      job->work);
}

void DeviceWorker::run_select(DeviceJob& job, SelectJob& select) {
  Selection selection;
  const bool done = run_pieces(job, [&] {
    selection = execute(*caster_, select.area, select.select, select.triangle_object, [&] {
      busy_since_ns_ = 0;
      ++dispatches_;
      between_pieces(
          job, "the selection did not finish within the per-request time (--request-timeout-ms)");
    });
    busy_since_ns_ = 0;
    ++dispatches_;
    rays_ += selection.pixels;
  });
  if (done) job.done.set_value(DeviceResult{std::move(selection)});
}

void DeviceWorker::run_frame(DeviceJob& job, FrameJob& frame) {
  FrameWork work;
  work.count = 1;
  work.size = glm::uvec2(frame.view.size);
  work.view = [&](std::size_t) { return frame.view; };
  work.open = [&](std::size_t, const gpu::View&) { return std::move(frame.sink); };
  work.after_tile = [&](std::uint64_t pixels, bool last) {
    busy_since_ns_ = 0;
    ++dispatches_;
    rays_ += pixels;
    if (last) return;
    between_pieces(job,
                   "the frame did not finish within the per-request time (--request-timeout-ms); "
                   "nothing was written");
  };
  FrameHits result;
  const bool done =
      run_pieces(job, [&] { result.hits = execute_frames(*caster_, kFrameTile, work).hits; });
  if (!done) return;
  ++frames_;
  job.done.set_value(DeviceResult{result});
}

}  // namespace vkpick::service
