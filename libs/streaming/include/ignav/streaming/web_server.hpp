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
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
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
};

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
