// The framing rules of an HTTP/1.1 request (RFC 9112, section 6), checked on its request
// line and headers before any body byte is read. A request whose body length is not
// exactly one value every HTTP parser agrees on is refused and its connection closed: a
// proxy in front (deploy/nginx) and this service could otherwise split one connection's
// bytes into different requests (request smuggling). docs/service.md ("HTTP framing")
// lists the rules.
#ifndef VKPICK_SERVICE_HTTP_FRAMING_H
#define VKPICK_SERVICE_HTTP_FRAMING_H

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vkpick::service {

// Header fields as received, in order, names in any case.
using HeaderFields = std::vector<std::pair<std::string, std::string>>;

struct FramingLimits {
  std::uint64_t max_body_bytes = 0;          // a larger Content-Length is 413
  std::size_t max_header_fields = 100;       // more fields is 431
  std::size_t max_header_bytes = 32 * 1024;  // names and values together; more is 431
};

// ok() when the request's framing is sound; else the status to refuse it with (400, 413,
// 431 or 501) and why, naming the header. A refused request's connection must be closed:
// where its body ends is unknown.
struct FramingVerdict {
  int status = 0;
  std::string reason;
  // A sound chunked request: httplib's chunk parser takes sizes RFC 9112 does not (a "0x"
  // prefix, an empty size), so its connection carries no request after this one.
  bool close_after = false;
  bool ok() const { return status == 0; }
};

// Whether httplib reads a body for `method` (the others are answered without reading one,
// so a body on them would be read as the next request).
bool method_reads_body(std::string_view method);

FramingVerdict check_framing(std::string_view method, std::string_view version,
                             const HeaderFields& headers, const FramingLimits& limits);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_HTTP_FRAMING_H
