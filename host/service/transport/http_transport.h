// HTTP/1.1 + JSON on cpp-httplib (docs/service.md):
//   POST /v1/pick, POST /v1/cast, POST /v1/select, PUT /v1/camera, POST /v1/frame, GET /v1/info,
//   GET /v1/health, POST /v1/shutdown (only with --token).
// The body is the stdio request without "op" (the route names it); the response is the
// same object, with the HTTP status of its error code.
//
// With a token every request needs "Authorization: Bearer TOKEN" (compared in constant
// time). Without one (loopback only) requests must carry a loopback Host header and no
// foreign Origin, so a web page cannot reach the service through the user's browser.
#ifndef VKPICK_SERVICE_TRANSPORT_HTTP_TRANSPORT_H
#define VKPICK_SERVICE_TRANSPORT_HTTP_TRANSPORT_H

#include <chrono>
#include <string>

#include "service/transport/access.h"
#include "service/service.h"
#include "service/shutdown.h"

namespace vkpick::service {

struct HttpOptions {
  ListenAddress listen;
  std::string token;  // empty: none (then the address must be loopback)
  // From a request's first byte to its last, headers and body (deadline_server.h).
  std::chrono::milliseconds read_deadline{10000};
};

// Serves until shutdown is requested, then stops accepting, finishes the requests in
// flight and returns. RuntimeFailure when the address cannot be bound.
void run_http(Service& service, const HttpOptions& options, Shutdown& shutdown);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_TRANSPORT_HTTP_TRANSPORT_H
