#include "service/transport/http_framing.h"

#include <algorithm>
#include <cctype>

namespace vkpick::service {

namespace {

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The transfer codings of every Transfer-Encoding field, in order, trimmed and lowercased
// (empty list elements dropped, as RFC 9110 section 5.6.1 says a recipient does).
std::vector<std::string> codings(const std::vector<std::string_view>& fields) {
  std::vector<std::string> out;
  for (std::string_view f : fields) {
    while (true) {
      const std::size_t comma = f.find(',');
      const std::string_view item = trim(f.substr(0, comma));
      if (!item.empty()) out.push_back(lower(item));
      if (comma == std::string_view::npos) break;
      f.remove_prefix(comma + 1);
    }
  }
  return out;
}

FramingVerdict refuse(int status, std::string reason) {
  return {status, std::move(reason)};
}

FramingVerdict check_transfer_encoding(std::string_view version,
                                       const std::vector<std::string_view>& te, bool has_length) {
  if (version == "HTTP/1.0")
    return refuse(
        400, "Transfer-Encoding in an HTTP/1.0 request (RFC 9112 section 6.1: faulty framing)");
  if (has_length)
    return refuse(400,
                  "both Transfer-Encoding and Content-Length (RFC 9112 section 6.3: the length is "
                  "ambiguous)");
  const std::vector<std::string> list = codings(te);
  if (list.empty() || list.back() != "chunked")
    return refuse(
        400, "Transfer-Encoding whose final coding is not chunked: the body's length is unknown");
  if (std::count(list.begin(), list.end(), "chunked") > 1)
    return refuse(400, "Transfer-Encoding applies chunked more than once");
  for (const std::string& c : list)
    if (c != "chunked")
      return refuse(501, "transfer coding '" + c + "' is not supported (only chunked)");
  // The one coding is chunked; httplib decodes it only from a single field that says
  // exactly "chunked", so any other spelling of the same list is refused rather than
  // read with another length.
  if (te.size() != 1 || !iequals(te.front(), "chunked"))
    return refuse(400, "Transfer-Encoding must be the single value \"chunked\"");
  FramingVerdict chunked;
  chunked.close_after = true;
  return chunked;
}

FramingVerdict check_content_length(const std::vector<std::string_view>& cl, bool reads_body,
                                    const FramingLimits& limits) {
  if (cl.size() > 1) return refuse(400, "more than one Content-Length field");
  const std::string_view v = trim(cl.front());
  if (v.empty() || !std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return refuse(400, "Content-Length '" + std::string(v.substr(0, 40)) +
                           "' is not a decimal number of bytes");
  std::uint64_t n = 0;
  for (char c : v) {
    const std::uint64_t digit = static_cast<std::uint64_t>(c - '0');
    if (n > (UINT64_MAX - digit) / 10)
      return refuse(400, "Content-Length " + std::string(v.substr(0, 40)) + " overflows");
    n = n * 10 + digit;
  }
  if (n > 0 && !reads_body)
    return refuse(400,
                  "a body (Content-Length " + std::string(v) + ") on a request that takes none");
  if (n > limits.max_body_bytes)
    return refuse(413, "request body past " + std::to_string(limits.max_body_bytes) +
                           " bytes (--max-request-bytes)");
  return {};
}

}  // namespace

bool method_reads_body(std::string_view method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE" ||
         method == "PRI";
}

FramingVerdict check_framing(std::string_view method, std::string_view version,
                             const HeaderFields& headers, const FramingLimits& limits) {
  if (headers.size() > limits.max_header_fields)
    return refuse(431, "more than " + std::to_string(limits.max_header_fields) + " header fields");
  std::size_t bytes = 0;
  std::vector<std::string_view> te, cl;
  for (const auto& [name, value] : headers) {
    bytes += name.size() + value.size();
    if (iequals(name, "Transfer-Encoding")) te.push_back(value);
    if (iequals(name, "Content-Length")) cl.push_back(value);
  }
  if (bytes > limits.max_header_bytes)
    return refuse(431, "header fields past " + std::to_string(limits.max_header_bytes) + " bytes");
  const bool reads_body = method_reads_body(method);
  if (!te.empty()) {
    if (!reads_body) return refuse(400, "Transfer-Encoding on a request that takes no body");
    return check_transfer_encoding(version, te, !cl.empty());
  }
  // Neither: the body is empty (RFC 9112 section 6.3, item 7), as httplib reads it.
  if (!cl.empty()) return check_content_length(cl, reads_body, limits);
  return {};
}

}  // namespace vkpick::service
