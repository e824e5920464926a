// shutdown: the service stops accepting, finishes what is in flight and exits 0
// (docs/service.md).
#include <iostream>

#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

Response ShutdownOp::submit(Accepted& a) {
  std::cerr << "vkpick serve: shutdown requested\n";
  a.service->begin_shutdown();
  if (a.service->options().on_shutdown) a.service->options().on_shutdown();
  return {json{{"id", a.id}, {"shutting_down", true}}};
}

}  // namespace vkpick::service
