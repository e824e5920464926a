// libFuzzer target: the service request parser (host/service/protocol.h). The first byte
// picks the entry point: a stdio request line, or an HTTP body for one of the ops. Both
// promise never to throw; every answer must be a request or an error, and the response
// for an error must serialise.
#include <cstdlib>

#include "fuzz_support.h"
#include "service/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using namespace vkpick::service;
  Limits limits;
  limits.max_request_bytes = 1 << 16;
  limits.max_rays = 1024;
  const std::string_view text = vkpick::fuzz::as_text(data + 1, size - 1);
  const Op op = static_cast<Op>(data[0] % kOps);  // every op, 128 + i being op i
  const Parsed p = data[0] < 128 ? parse_line(text, limits) : parse_body(op, text, limits);
  if (p.request.has_value() == p.error.has_value()) std::abort();
  if (p.error) (void)dump(error_response(p.id, p.error->code, p.error->what()));
  return 0;
}
