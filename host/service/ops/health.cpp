// health: the service's and the device's state, answered without waiting for the device
// (docs/service.md); any status but ok is HTTP 503.
#include <chrono>

#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

// The HTTP status from the same look at the device as the body's: a recovery that ends in
// between must not give 200 with "recovering".
Response HealthOp::submit(Accepted& a) {
  json body = a.service->health_json();
  const bool ok = body["status"] == "ok";
  body["id"] = a.id;
  return {std::move(body), ok ? 200 : 503};
}

json Service::health_json() const {
  const auto scene = this->scene();
  const DeviceStatus d = scene->worker.status();
  const bool stalled = d.busy_s * 1000.0 >= double(options_.limits.request_timeout.count());
  const char* status = d.state == DeviceState::recovering ? "recovering"
                       : d.lost                           ? "device_lost"
                       : stalled                          ? "stalled"
                       : shutting_down_                   ? "shutting_down"
                                                          : "ok";
  return {{"status", status},
          {"uptime_s", std::chrono::duration<double>(Clock::now() - started_).count()},
          {"queued", d.queued},
          {"mesh_hash", scene->hash},
          {"device",
           {{"name", scene->worker.device_name()},
            {"lost", d.lost},
            {"recovering", d.state == DeviceState::recovering},
            {"recoveries", d.recoveries},
            {"failed_recoveries", d.failed_recoveries},
            {"busy_s", d.busy_s},
            {"out_of_device_memory", d.out_of_device_memory},
            {"errors", d.device_errors},
            {"last_error", d.last_error.empty() ? json(nullptr) : json(d.last_error)}}}};
}

}  // namespace vkpick::service
