#include "service/http_transport.h"

#include <iostream>
#include <thread>

#include "core/errors.h"
#include "service/connection_pool.h"
#include "service/httplib_system.h"

namespace vkpick::service {

namespace {

// Rejected connections waiting for their 503 before the accept loop itself waits.
constexpr std::size_t kRejectBacklog = 64;

void send(httplib::Response& res, const Response& r) {
  res.status = r.http_status;
  if (r.http_status == 429 || r.http_status == 503) res.set_header("Retry-After", "1");
  res.set_content(dump(r.body) + "\n", "application/json");
}

void send_error(Service& service, httplib::Response& res, ErrorCode code, const std::string& message) {
  service.count_error(code);
  send(res, {error_response(nullptr, code, message), http_status(code)});
}

struct Route {
  const char* path;
  const char* method;
  Op op;
};
constexpr Route kRoutes[] = {
    {"/v1/pick", "POST", Op::pick},     {"/v1/cast", "POST", Op::cast},
    {"/v1/camera", "PUT", Op::camera},  {"/v1/frame", "POST", Op::frame},
    {"/v1/info", "GET", Op::info},      {"/v1/health", "GET", Op::health},
    {"/v1/shutdown", "POST", Op::shutdown},
};

}  // namespace

void run_http(Service& service, const HttpOptions& options, Shutdown& shutdown) {
  const Limits& limits = service.limits();
  httplib::Server server;
  server.new_task_queue = [&] { return new ConnectionPool(limits.max_connections, kRejectBacklog); };
  server.set_payload_max_length(limits.max_request_bytes);
  server.set_read_timeout(5, 0);
  server.set_write_timeout(5, 0);
  server.set_keep_alive_timeout(2);
  server.set_keep_alive_max_count(10000);
  server.set_tcp_nodelay(true);

  server.set_pre_routing_handler([&](const httplib::Request& req, httplib::Response& res) {
    using H = httplib::Server::HandlerResponse;
    if (ConnectionPool::rejecting()) {
      res.set_header("Connection", "close");
      send_error(service, res, ErrorCode::overloaded,
                 "more than " + std::to_string(limits.max_connections) +
                     " connections at once (--max-connections); retry later");
      return H::Handled;
    }
    if (!options.token.empty()) {
      const std::string auth = req.get_header_value("Authorization");
      if (!constant_time_equal(bearer_token(auth), options.token)) {
        res.set_header("WWW-Authenticate", "Bearer");
        send_error(service, res, ErrorCode::unauthorized, "missing or wrong bearer token");
        return H::Handled;
      }
    } else if (!is_loopback_host_header(req.get_header_value("Host")) ||
               !is_loopback_origin(req.get_header_value("Origin"))) {
      send_error(service, res, ErrorCode::forbidden,
                 "a loopback service answers only loopback Host and Origin headers");
      return H::Handled;
    }
    return H::Unhandled;
  });

  for (const Route& route : kRoutes) {
    const Op op = route.op;
    auto handler = [&service, &options, op](const httplib::Request& req, httplib::Response& res) {
      if (op == Op::shutdown && options.token.empty()) {
        send_error(service, res, ErrorCode::forbidden,
                   "shutdown over HTTP needs the service to run with --token; stop it with SIGTERM");
        return;
      }
      send(res, service.handle(parse_body(op, req.body, service.limits())));
      if (op == Op::shutdown) res.set_header("Connection", "close");
    };
    const std::string method = route.method;
    if (method == "GET") server.Get(route.path, handler);
    if (method == "POST") server.Post(route.path, handler);
    if (method == "PUT") server.Put(route.path, handler);
    // The other methods on a known path: 405 rather than httplib's 404.
    auto wrong = [&service, method](const httplib::Request& req, httplib::Response& res) {
      res.set_header("Allow", method);
      send_error(service, res, ErrorCode::method_not_allowed,
                 req.method + " " + req.path + ": use " + method);
    };
    if (method != "GET") server.Get(route.path, wrong);
    if (method != "POST") server.Post(route.path, wrong);
    if (method != "PUT") server.Put(route.path, wrong);
    server.Patch(route.path, wrong);
    server.Delete(route.path, wrong);
  }

  // Statuses httplib sets itself (no route, body past the limit, malformed request) get
  // a JSON body too; responses that already have one are left alone.
  server.set_error_handler([&](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    ErrorCode code = ErrorCode::bad_request;
    std::string message = "malformed HTTP request";
    if (res.status == 404) {
      code = ErrorCode::not_found;
      message = "no route " + req.method + " " + req.path +
                " (POST /v1/pick, POST /v1/cast, PUT /v1/camera, POST /v1/frame, GET /v1/info, "
                "GET /v1/health, POST /v1/shutdown)";
    } else if (res.status == 413) {
      code = ErrorCode::too_large;
      message = "request body past " + std::to_string(limits.max_request_bytes) + " bytes (--max-request-bytes)";
    } else if (res.status >= 500) {
      code = ErrorCode::internal;
      message = "internal error";
    }
    const int status = res.status;
    send_error(service, res, code, message);
    res.status = status;
  });
  server.set_exception_handler([&](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string message = "internal error";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      message = e.what();
    } catch (...) {
    }
    send_error(service, res, ErrorCode::internal, message);
  });

  const ListenAddress& addr = options.listen;
  int port = addr.port;
  if (port == 0) {
    port = server.bind_to_any_port(addr.host);
    if (port <= 0) throw RuntimeFailure("cannot listen on " + addr.host + ": no free port or bad address");
  } else if (!server.bind_to_port(addr.host, port)) {
    throw RuntimeFailure("cannot listen on " + addr.host + ":" + std::to_string(port) +
                         " (address in use, or not an address of this machine)");
  }
  const bool v6 = addr.host.find(':') != std::string::npos;
  std::cerr << "vkpick serve: listening on http://" << (v6 ? "[" : "") << addr.host << (v6 ? "]" : "") << ":"
            << port << (options.token.empty() ? "" : " (bearer token required)") << std::endl;
  std::thread listener([&] {
    server.listen_after_bind();
    shutdown.request("listener stopped");
  });
  shutdown.wait();
  server.stop();     // closes the listening socket; connections finish their request
  listener.join();   // returns once every connection worker is done
  service.begin_shutdown();
}

}  // namespace vkpick::service
