// The service's limits: what one request may ask for and how much the service holds at
// once. Every limit has a flag on `vkpick serve`; past a limit the request gets a clear
// error (docs/service.md), so memory stays bounded whatever clients send.
#ifndef VKPICK_SERVICE_LIMITS_H
#define VKPICK_SERVICE_LIMITS_H

#include <chrono>
#include <cstddef>

namespace vkpick::service {

struct Limits {
  // Bytes of one request: a stdio line, or an HTTP body.
  std::size_t max_request_bytes = 8u << 20;
  // Pixels of one pick, rays of one cast.
  std::size_t max_rays = 65536;
  // HTTP connections served at once; more are answered 503 and closed.
  std::size_t max_connections = 32;
  // Requests queued for the device at once; more are answered "overloaded".
  std::size_t max_pending = 4096;
  // Wall time from receiving a request to its answer. A request still queued when it
  // runs out is answered "timeout"; a frame is abandoned between tiles.
  std::chrono::milliseconds request_timeout{30000};
  // How long a batch may wait for company, and only while requests are arriving
  // together (an idle service dispatches at once).
  std::chrono::microseconds batch_window{1000};
  // Rays in one batched dispatch (several requests together).
  std::size_t max_batch_rays = 262144;
  // After a lost device: attempts at making it again before the service gives up and
  // exits (kExitDeviceGone), and the wait before the second attempt (doubling, at most
  // 5 s; the first attempt is at once).
  unsigned recovery_attempts = 5;
  std::chrono::milliseconds recovery_backoff{100};
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_LIMITS_H
