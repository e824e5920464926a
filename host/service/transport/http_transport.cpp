#include "service/transport/http_transport.h"

#include <iostream>
#include <thread>

#include "base/errors.h"
#include "service/transport/connection_pool.h"
#include "service/transport/deadline_server.h"
#include "service/transport/http_framing.h"
#include "service/transport/httplib_system.h"
#include "service/images.h"
#include "service/scene_listing.h"
#include "viewer_files.h"

namespace vkpick::service {

namespace {

// Rejected connections waiting for their 503 before the accept loop itself waits.
constexpr std::size_t kRejectBacklog = 64;

void send(httplib::Response& res, const Response& r) {
  res.status = r.http_status;
  if (r.http_status == 429 || r.http_status == 503) res.set_header("Retry-After", "1");
  res.set_content(dump(r.body) + "\n", "application/json");
}

void send_error(Service& service, httplib::Response& res, ErrorCode code,
                const std::string& message) {
  service.count_error(code);
  send(res, {error_response(nullptr, code, message), http_status(code)});
}

// Every response: scripts, styles, images and requests from the service's own origin only,
// no frames, no plugins, no form posts elsewhere.
constexpr const char* kContentSecurityPolicy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; connect-src 'self'; "
    "base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

const char* content_type(const std::string& path) {
  auto ends = [&](const char* ext) {
    const std::string e(ext);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

// The viewer's files, compiled in (viewer_files.h); "/" is index.html. Null for any other
// path: no URL ever names a file on disk.
const embedded::File* viewer_file(const std::string& path) {
  const std::string name = path == "/" ? "/index.html" : path;
  for (const embedded::File& f : embedded::kEmbeddedFiles)
    if (name == f.path) return &f;
  return nullptr;
}

// httplib's routes are regular expressions: a file's path matched literally.
std::string literal_pattern(const std::string& path) {
  std::string out;
  for (char c : path) {
    if (std::string_view(".[]{}()*+?^$|\\").find(c) != std::string_view::npos) out += '\\';
    out += c;
  }
  return out;
}

// The methods other than `method` on a known path: 405 with Allow, rather than httplib's 404.
void refuse_other_methods(httplib::Server& server, Service& service, const std::string& path,
                          const std::string& method) {
  auto wrong = [&service, method](const httplib::Request& req, httplib::Response& res) {
    res.set_header("Allow", method);
    send_error(service, res, ErrorCode::method_not_allowed,
               req.method + " " + req.path + ": use " + method);
  };
  if (method != "GET") server.Get(path, wrong);
  if (method != "POST") server.Post(path, wrong);
  if (method != "PUT") server.Put(path, wrong);
  server.Patch(path, wrong);
  server.Delete(path, wrong);
}

struct Route {
  const char* path;
  const char* method;
  Op op;
};
constexpr Route kRoutes[] = {
    {"/v1/pick", "POST", Op::pick},     {"/v1/cast", "POST", Op::cast},
    {"/v1/select", "POST", Op::select}, {"/v1/camera", "PUT", Op::camera},
    {"/v1/frame", "POST", Op::frame},   {"/v1/info", "GET", Op::info},
    {"/v1/health", "GET", Op::health},  {"/v1/shutdown", "POST", Op::shutdown},
};

HeaderFields header_fields(const httplib::Headers& headers) {
  return {headers.begin(), headers.end()};
}

// One HTTP server's handlers, from admission to the error bodies; lives while the server
// serves. A new JSON op is a row of kRoutes; a check of every request before its body is
// read (its framing too) belongs in admit.
class Api {
 public:
  Api(Service& service, const HttpOptions& options)
      : service_(service),
        options_(options),
        limits_(service.limits()),
        framing_{limits_.max_request_bytes},
        late_message_("the request did not arrive whole within " +
                      std::to_string(options.read_deadline.count()) +
                      " ms of its first byte (--read-deadline-ms)") {}

  // The 408 body of a request that did not arrive whole (DeadlineServer).
  std::string late_body() const {
    service_.count_error(ErrorCode::request_timeout);
    return dump(error_response(nullptr, ErrorCode::request_timeout, late_message_)) + "\n";
  }

  void install(httplib::Server& server) {
    server.set_pre_routing_handler(
        [this](const httplib::Request& req, httplib::Response& res) { return admit(req, res); });
    add_op_routes(server);
    add_scene_route(server);
    add_scenes_route(server);
    add_image_route(server);
    add_viewer_routes(server);
    server.set_error_handler(
        [this](const httplib::Request& req, httplib::Response& res) { on_error(req, res); });
    server.set_exception_handler([this](const httplib::Request&, httplib::Response& res,
                                        std::exception_ptr ep) { on_exception(res, ep); });
  }

 private:
  // Every request, before routing and before its body is read: the security headers, then
  // its framing (http_framing.h), then past --max-connections 503, then the bearer token or
  // (without one) loopback Host and Origin headers.
  httplib::Server::HandlerResponse admit(const httplib::Request& req, httplib::Response& res) {
    using H = httplib::Server::HandlerResponse;
    res.set_header("Content-Security-Policy", kContentSecurityPolicy);
    res.set_header("X-Content-Type-Options", "nosniff");
    // Before any body byte is read (httplib reads it after this handler).
    const FramingVerdict v =
        check_framing(req.method, req.version, header_fields(req.headers), framing_);
    if (!v.ok()) {
      refuse_framing(res, v);
      return H::Handled;
    }
    if (v.close_after) {
      res.set_header("Connection", "close");
      DeadlineServer::close_after_response();
    }
    // The viewer's static files hold no data of the service: a browser loads them without
    // the token (it cannot send one for a page load), and the page then asks for it.
    const bool page = req.method == "GET" && viewer_file(req.path) != nullptr;
    if (ConnectionPool::rejecting()) {
      res.set_header("Connection", "close");
      send_error(service_, res, ErrorCode::overloaded,
                 "more than " + std::to_string(limits_.max_connections) +
                     " connections at once (--max-connections); retry later");
      return H::Handled;
    }
    if (!options_.token.empty()) {
      if (page) return H::Unhandled;
      const std::string auth = req.get_header_value("Authorization");
      if (!constant_time_equal(bearer_token(auth), options_.token)) {
        res.set_header("WWW-Authenticate", "Bearer");
        send_error(service_, res, ErrorCode::unauthorized, "missing or wrong bearer token");
        return H::Handled;
      }
    } else if (!is_loopback_host_header(req.get_header_value("Host")) ||
               !is_loopback_origin(req.get_header_value("Origin"))) {
      send_error(service_, res, ErrorCode::forbidden,
                 "a loopback service answers only loopback Host and Origin headers");
      return H::Handled;
    }
    return H::Unhandled;
  }

  // The JSON ops: the body parsed for the route's op, submitted and waited for.
  void add_op_routes(httplib::Server& server) {
    for (const Route& route : kRoutes) {
      const Op op = route.op;
      auto handler = [this, op](const httplib::Request& req, httplib::Response& res) {
        if (op == Op::shutdown && options_.token.empty()) {
          send_error(
              service_, res, ErrorCode::forbidden,
              "shutdown over HTTP needs the service to run with --token; stop it with SIGTERM");
          return;
        }
        send(res, service_.handle(parse_body(op, req.body, limits_)));
        if (op == Op::shutdown) res.set_header("Connection", "close");
      };
      const std::string method = route.method;
      if (method == "GET") server.Get(route.path, handler);
      if (method == "POST") server.Post(route.path, handler);
      if (method == "PUT") server.Put(route.path, handler);
      refuse_other_methods(server, service_, route.path, method);
    }
  }

  // PUT /v1/scene: reload the scene from under --scene-root (docs/service.md, "Reload").
  void add_scene_route(httplib::Server& server) {
    server.Put("/v1/scene", [this](const httplib::Request& req, httplib::Response& res) {
      if (options_.token.empty()) {
        send_error(
            service_, res, ErrorCode::forbidden,
            "scene reload over HTTP needs the service to run with --token; send it SIGHUP instead");
        return;
      }
      send(res, service_.reload_request(req.body));
    });
    refuse_other_methods(server, service_, "/v1/scene", "PUT");
  }

  // GET /v1/scenes: the mesh files under --scene-root, for the viewer's scene chooser.
  void add_scenes_route(httplib::Server& server) {
    server.Get("/v1/scenes", [this](const httplib::Request&, httplib::Response& res) {
      const std::string& root = service_.scene_root();
      if (root.empty())
        return send_error(service_, res, ErrorCode::forbidden,
                          "no --scene-root: this service lists and reloads no scenes");
      try {
        res.set_content(dump(scene_listing_json(root)) + "\n", "application/json");
      } catch (const std::filesystem::filesystem_error& e) {
        send_error(service_, res, ErrorCode::io_error, "--scene-root " + root + ": " + e.what());
      }
    });
    refuse_other_methods(server, service_, "/v1/scenes", "GET");
  }

  // A request whose framing check_framing refuses: its status and reason, and the
  // connection closed after the answer (where its body ends is unknown, so no further
  // request is read).
  void refuse_framing(httplib::Response& res, const FramingVerdict& v) {
    send_error(service_, res, v.status == 413 ? ErrorCode::too_large : ErrorCode::bad_request,
               v.reason);
    res.status = v.status;
    res.set_header("Connection", "close");
    DeadlineServer::close_after_response();
  }

  // GET /v1/image: the PNG of a frame (docs/service.md).
  void add_image_route(httplib::Server& server) {
    server.Get("/v1/image", [this](const httplib::Request& req, httplib::Response& res) {
      ImageOp q;
      try {
        q = ImageOp::parse(req.params);
      } catch (const ServiceError& e) {
        send_error(service_, res, e.code, e.what());
        return;
      }
      const ImageAnswer a = service_.image(q);
      if (a.error) return send(res, *a.error);
      const std::vector<std::uint8_t>& png = a.pictures->of(q.kind);
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Vkpick-Cache", a.cached ? "hit" : "miss");
      res.set_content(reinterpret_cast<const char*>(png.data()), png.size(), "image/png");
    });
    refuse_other_methods(server, service_, "/v1/image", "GET");
  }

  // The viewer page and its files.
  static void add_viewer_routes(httplib::Server& server) {
    for (const embedded::File& f : embedded::kEmbeddedFiles) {
      auto serve = [&f](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-cache");
        res.set_content(reinterpret_cast<const char*>(f.data), f.size, content_type(f.path));
      };
      server.Get(literal_pattern(f.path), serve);
      if (std::string(f.path) == "/index.html") server.Get("/", serve);
    }
  }

  // Statuses httplib sets itself (no route, body past the limit, malformed request) get a
  // JSON body too; responses that already have one are left alone.
  void on_error(const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    ErrorCode code = ErrorCode::bad_request;
    std::string message = "malformed HTTP request";
    if (DeadlineServer::request_read_expired()) {
      // httplib says 400 for a request it could not read whole; this one was too slow.
      code = ErrorCode::request_timeout;
      message = late_message_;
      res.status = http_status(code);
      res.set_header("Connection", "close");
    } else if (res.status == 404) {
      code = ErrorCode::not_found;
      message = "no route " + req.method + " " + req.path +
                " (GET / the viewer, POST /v1/pick, POST /v1/cast, POST /v1/select, PUT "
                "/v1/camera, PUT /v1/scene, "
                "GET /v1/scenes, POST /v1/frame, GET /v1/image, GET /v1/info, GET /v1/health, POST "
                "/v1/shutdown)";
    } else if (res.status == 400 || res.status == 414) {
      // httplib's own: a request line past 8 KiB (414), a header line past 8 KiB or a
      // malformed request line or chunk (400). Where the request ends is unknown.
      if (res.status == 414) message = "request line past 8192 bytes";
      res.set_header("Connection", "close");
      DeadlineServer::close_after_response();
    } else if (res.status == 413) {
      code = ErrorCode::too_large;
      message = "request body past " + std::to_string(limits_.max_request_bytes) +
                " bytes (--max-request-bytes)";
    } else if (res.status >= 500) {
      code = ErrorCode::internal;
      message = "internal error";
    }
    const int status = res.status;
    send_error(service_, res, code, message);
    res.status = status;
  }

  void on_exception(httplib::Response& res, std::exception_ptr ep) {
    std::string message = "internal error";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      message = e.what();
    } catch (...) {
    }
    send_error(service_, res, ErrorCode::internal, message);
  }

  Service& service_;
  const HttpOptions& options_;
  const Limits& limits_;
  const FramingLimits framing_;
  const std::string late_message_;
};

// Binds the address (port 0: any free one) and logs it. RuntimeFailure when it cannot.
void bind_and_log(DeadlineServer& server, const HttpOptions& options) {
  const ListenAddress& addr = options.listen;
  int port = addr.port;
  if (port == 0) {
    port = server.bind_to_any_port(addr.host);
    if (port <= 0)
      throw RuntimeFailure("cannot listen on " + addr.host + ": no free port or bad address");
  } else if (!server.bind_to_port(addr.host, port)) {
    throw RuntimeFailure("cannot listen on " + addr.host + ":" + std::to_string(port) +
                         " (address in use, or not an address of this machine)");
  }
  const bool v6 = addr.host.find(':') != std::string::npos;
  std::cerr << "vkpick serve: listening on http://" << (v6 ? "[" : "") << addr.host
            << (v6 ? "]" : "") << ":" << port
            << (options.token.empty() ? "" : " (bearer token required)") << std::endl;
}

}  // namespace

void run_http(Service& service, const HttpOptions& options, Shutdown& shutdown) {
  const Limits& limits = service.limits();
  Api api(service, options);
  DeadlineServer server(options.read_deadline, [&api] { return api.late_body(); });
  server.new_task_queue = [&] {
    return new ConnectionPool(limits.max_connections, kRejectBacklog);
  };
  server.set_payload_max_length(limits.max_request_bytes);
  server.set_read_timeout(5, 0);
  server.set_write_timeout(5, 0);
  server.set_keep_alive_timeout(2);
  server.set_keep_alive_max_count(10000);
  server.set_tcp_nodelay(true);
  api.install(server);
  bind_and_log(server, options);
  std::thread listener([&] {
    server.listen_after_bind();
    shutdown.request("listener stopped");
  });
  shutdown.wait();
  server.stop();    // closes the listening socket; connections finish their request
  listener.join();  // returns once every connection worker is done
  service.begin_shutdown();
}

}  // namespace vkpick::service
