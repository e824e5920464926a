// Who may talk to the HTTP service: the listen address (loopback unless --allow-remote),
// the bearer token, and the checks that keep a loopback service from being driven by a
// web page in the user's browser (DNS rebinding, cross-site requests).
#ifndef VKPICK_SERVICE_TRANSPORT_ACCESS_H
#define VKPICK_SERVICE_TRANSPORT_ACCESS_H

#include <string>
#include <string_view>

namespace vkpick::service {

struct ListenAddress {
  std::string host;  // as httplib binds it: "127.0.0.1", "::1", "0.0.0.0", ...
  int port = 0;      // 0: any free port (the chosen one is logged)
  bool loopback = false;
};

// "HOST:PORT" or "[IPV6]:PORT"; "localhost" means 127.0.0.1. InputError when malformed.
ListenAddress parse_listen(const std::string& text);

// 127.0.0.0/8 or ::1 (as text).
bool is_loopback_ip(std::string_view host);

// Equal strings, in time that depends only on the lengths, not on where they differ.
bool constant_time_equal(std::string_view a, std::string_view b);

// The token of an "Authorization: Bearer TOKEN" header value, empty when it has none.
std::string_view bearer_token(std::string_view authorization);

// Whether a Host header names this loopback service (127.x, localhost, [::1], with or
// without a port). A browser tricked by DNS rebinding sends the attacker's host name.
bool is_loopback_host_header(std::string_view host);

// Whether an Origin header is absent or a loopback origin (http://127.0.0.1:PORT, ...).
bool is_loopback_origin(std::string_view origin);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_TRANSPORT_ACCESS_H
