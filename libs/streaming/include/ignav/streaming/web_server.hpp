// SPDX-License-Identifier: BSD-3-Clause
// The viewer's server: HTTP for the bundled page and a small JSON API, and a WebSocket that
// carries live state to every open page and commands back (Boost.Beast, its own I/O thread).
//
// Loopback unless told otherwise. Static files come from one folder only (no "..", no links out
// of it). Route handlers run on the I/O thread and should be quick; a large body (a volume) is
// shared, not copied. Each WebSocket client has a bounded queue, so the sender never waits: when
// a slow page falls behind, its oldest queued broadcasts are dropped (counted), as each is
// superseded by the next; messages sent to that page alone (replies to its commands) are kept
// ahead of them, within a bound of their own. The library never logs: the app does, from the
// event callback.
//
// Any page the user opens elsewhere can make the browser send requests here, so every request
// (files, routes and the WebSocket upgrade alike) is checked before it is served:
//  - Host must be an IP literal, "localhost" or one of allowed_hosts. A page whose own name was
//    made to resolve to this machine (DNS rebinding) sends its own name, and gets 403.
//  - Origin, where the request has one (browsers send it with every WebSocket upgrade and every
//    cross-site POST), must be this server's own (http://<Host>) or one of allowed_origins;
//    "null" (a sandboxed frame, a file:// page) is refused with the rest.
//  - A request that changes state (any method but GET and HEAD) must say Content-Type:
//    application/json, which a foreign page cannot send without a CORS preflight that this server
//    never grants (a text/plain form post gets 415).
// A program that sends no Origin (curl, Slicer's scripts, the tests) is not a browser page and is
// served. Refusals come to the event callback as http_error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ignav/core/result.hpp"

namespace ignav::streaming::web {

struct Request {
  std::string method;  ///< "GET", "POST", ...
  std::string path;    ///< without the query
  std::string query;   ///< after '?', undecoded
  std::string body;
};

struct Response {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::shared_ptr<const std::string> body;  ///< shared, so a large body is served without copies

  [[nodiscard]] static Response json(std::string text, unsigned status = 200);
  /// {"error": message} with the status.
  [[nodiscard]] static Response error(unsigned status, const std::string& message);
  [[nodiscard]] static Response bytes(std::shared_ptr<const std::string> data, std::string content_type);
};

using RouteHandler = std::function<Response(const Request&)>;
struct Route {
  std::string method;
  std::string path;  ///< matched exactly
  RouteHandler handler;
};

struct WebEvent {
  enum class Kind { connected, message, closed, http_error };
  Kind kind = Kind::connected;
  std::uint64_t client = 0;  ///< the WebSocket client's id (0 for http_error)
  std::string peer;
  std::string text;  ///< message: what the page sent; closed / http_error: why
};
using WebEventHandler = std::function<void(const WebEvent&)>;

struct WebServerOptions {
  std::string bind_address = "127.0.0.1";  ///< "0.0.0.0" to serve other machines
  std::uint16_t port = 8090;               ///< 0: any free port (see WebServer::port)
  std::filesystem::path static_root;       ///< the bundled page; "/" serves index.html
  std::string websocket_path = "/ws";
  std::size_t queue_messages = 16;  ///< per WebSocket client, for broadcasts and for replies each; state is sent often, so few suffice
  std::size_t max_request_body_bytes = 16u << 20;
  std::size_t max_websocket_clients = 32;
  /// Host names the Host header may carry besides IP literals and "localhost" (case-insensitive,
  /// without a port): the machine's own name, where a remote bind is reached by it.
  std::vector<std::string> allowed_hosts;
  /// Origins besides the server's own whose pages may use it ("http://planner.lab:8080").
  std::vector<std::string> allowed_origins;
};

/// The headers a request is judged by before it is served.
struct RequestHeaders {
  std::string method;
  std::optional<std::string> host;  ///< absent: HTTP/1.0 without one
  std::optional<std::string> origin;
  std::string content_type;
};
/// Why a request is refused: the status (403 for Host and Origin, 415 for the content type) and
/// the reason, naming the header and its value.
struct Refusal {
  unsigned status = 403;
  std::string reason;
};
/// Whether a request with these headers may be served (see the top of this file); nullopt if so.
[[nodiscard]] std::optional<Refusal> refuse_request(const WebServerOptions& options, const RequestHeaders& headers);

struct WebClientStats {
  std::uint64_t client = 0;
  std::string peer;
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
};

class WebServer {
 public:
  /// Binds and starts serving. Errc::device when the address cannot be bound; Errc::not_found
  /// when static_root is not a folder. `on_event` runs on the I/O thread.
  [[nodiscard]] static Result<std::unique_ptr<WebServer>> start(const WebServerOptions& options, std::vector<Route> routes,
                                                                WebEventHandler on_event = {});
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  [[nodiscard]] std::uint16_t port() const;
  /// Queues a text message for every WebSocket client; returns at once.
  void broadcast(std::shared_ptr<const std::string> text);
  /// Queues a text message for one client (dropped if it is gone): a reply, which the client's
  /// broadcasts do not push out of its queue.
  void send(std::uint64_t client, std::shared_ptr<const std::string> text);
  [[nodiscard]] std::vector<WebClientStats> clients() const;
  /// Closes every connection and the listener; idempotent (the destructor calls it).
  void stop();

  struct Impl;

 private:
  explicit WebServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The Content-Type for a file name's extension (application/octet-stream when unknown).
[[nodiscard]] std::string content_type_for(const std::filesystem::path& file);

/// The file under `root` that a URL path names, or an error: Errc::invalid_argument for a path
/// that leaves the root ("..", a backslash, a NUL) and Errc::not_found for a missing file.
[[nodiscard]] Result<std::filesystem::path> resolve_static(const std::filesystem::path& root, const std::string& url_path);

}  // namespace ignav::streaming::web
