// cpp-httplib's HTTP server with a whole-request read deadline. httplib 0.11 times out each
// read on its own, so a client that trickles a byte every few seconds would hold its
// connection for as long as it kept going. Here the connection loop is our own: each
// request's request line, headers and body must all arrive within `read_deadline` of its
// first byte. Past it the reads fail, the request is answered 408 (request_timeout) and
// the connection is closed. Everything else (parsing, routing, writing) is httplib's.
#ifndef VKPICK_SERVICE_TRANSPORT_DEADLINE_SERVER_H
#define VKPICK_SERVICE_TRANSPORT_DEADLINE_SERVER_H

#include <chrono>
#include <functional>
#include <string>

#include "service/transport/httplib_system.h"

namespace vkpick::service {

class DeadlineServer final : public httplib::Server {
 public:
  // `late_body` gives the JSON body of the 408 sent when the deadline passes before the
  // request line was complete (httplib would close without a word).
  DeadlineServer(std::chrono::milliseconds read_deadline, std::function<std::string()> late_body);

  // True on a connection worker while its current request ran past the read deadline: for
  // the error handler, which then answers request_timeout instead of httplib's 400.
  static bool request_read_expired();

  // Called on a connection worker while it answers a request: the connection is closed
  // once the answer is written (a request whose framing was refused, or whose end
  // cannot be trusted: docs/service.md, "HTTP framing").
  static void close_after_response();

 private:
  bool process_and_close_socket(socket_t sock) override;

  const std::chrono::milliseconds read_deadline_;
  const std::function<std::string()> late_body_;
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_TRANSPORT_DEADLINE_SERVER_H
