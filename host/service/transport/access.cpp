#include "service/transport/access.h"

#include <arpa/inet.h>

#include <charconv>
#include <cstring>

#include "base/errors.h"

namespace vkpick::service {

bool is_loopback_ip(std::string_view host) {
  const std::string h(host);
  in_addr v4{};
  if (::inet_pton(AF_INET, h.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (::inet_pton(AF_INET6, h.c_str(), &v6) == 1)
    return std::memcmp(&v6, &in6addr_loopback, sizeof v6) == 0;
  return false;
}

ListenAddress parse_listen(const std::string& text) {
  auto bad = [&](const std::string& why) {
    return InputError("--listen '" + text + "': " + why +
                      " (expected HOST:PORT, e.g. 127.0.0.1:8080)");
  };
  std::string host, port;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':')
      throw bad("malformed [IPv6]:PORT");
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos) throw bad("no port");
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (host.find(':') != std::string::npos) throw bad("write IPv6 addresses as [ADDR]:PORT");
  }
  if (host.empty()) throw bad("no host");
  ListenAddress a;
  const char* b = port.data();
  const char* e = port.data() + port.size();
  auto [p, ec] = std::from_chars(b, e, a.port);
  if (ec != std::errc() || p != e || b == e || a.port < 0 || a.port > 65535) throw bad("bad port");
  a.host = host == "localhost" ? "127.0.0.1" : host;
  a.loopback = is_loopback_ip(a.host);
  return a;
}

bool constant_time_equal(std::string_view a, std::string_view b) {
  // Every byte of the longer string is read whatever the contents; the lengths are not
  // secret-dependent work.
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

std::string_view bearer_token(std::string_view v) {
  constexpr std::string_view scheme = "Bearer ";
  if (v.size() <= scheme.size()) return {};
  for (std::size_t i = 0; i < scheme.size(); ++i) {
    const char c = v[i];
    const char lower = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
    const char want =
        scheme[i] >= 'A' && scheme[i] <= 'Z' ? static_cast<char>(scheme[i] - 'A' + 'a') : scheme[i];
    if (lower != want) return {};
  }
  v.remove_prefix(scheme.size());
  while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
  while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
  return v;
}

namespace {

// The host part of "host", "host:port", "[v6]" or "[v6]:port".
std::string_view host_part(std::string_view h) {
  if (!h.empty() && h.front() == '[') {
    const auto close = h.find(']');
    if (close == std::string_view::npos) return {};
    return h.substr(1, close - 1);
  }
  const auto colon = h.find(':');
  return colon == std::string_view::npos ? h : h.substr(0, colon);
}

bool loopback_name(std::string_view host) {
  if (host.size() == 9) {
    std::string lower(host);
    for (char& c : lower) c = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
    if (lower == "localhost") return true;
  }
  return is_loopback_ip(host);
}

}  // namespace

bool is_loopback_host_header(std::string_view host) {
  return loopback_name(host_part(host));
}

bool is_loopback_origin(std::string_view origin) {
  if (origin.empty()) return true;
  for (std::string_view scheme : {"http://", "https://"}) {
    if (origin.substr(0, scheme.size()) == scheme) {
      origin.remove_prefix(scheme.size());
      return loopback_name(host_part(origin));
    }
  }
  return false;  // "null" (sandboxed pages, files) and anything else
}

}  // namespace vkpick::service
