// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/web_server.hpp"

#include <algorithm>
#include <cctype>
#include <atomic>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <fmt/format.h>

#include "listener.hpp"

namespace ignav::streaming::web {

Response Response::json(std::string text, unsigned status) {
  return {status, "application/json", std::make_shared<const std::string>(std::move(text))};
}

Response Response::error(unsigned status, const std::string& message) {
  std::string escaped;
  for (const char c : message) {
    if (c == '"' || c == '\\') escaped += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      escaped += ' ';
      continue;
    }
    escaped += c;
  }
  return json(fmt::format("{{\"error\": \"{}\"}}", escaped), status);
}

Response Response::bytes(std::shared_ptr<const std::string> data, std::string content_type) {
  return {200, std::move(content_type), std::move(data)};
}

std::string content_type_for(const std::filesystem::path& file) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},   {".json", "application/json"},             {".map", "application/json"},
      {".png", "image/png"},                 {".svg", "image/svg+xml"},                 {".wasm", "application/wasm"},
      {".ico", "image/x-icon"},              {".txt", "text/plain; charset=utf-8"}};
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

Result<std::filesystem::path> resolve_static(const std::filesystem::path& root, const std::string& url_path) {
  if (url_path.empty() || url_path.front() != '/') return fail(Errc::invalid_argument, fmt::format("the path '{}' does not start with '/'", url_path));
  if (url_path.find('\0') != std::string::npos || url_path.find('\\') != std::string::npos)
    return fail(Errc::invalid_argument, fmt::format("the path '{}' holds a backslash or a NUL", url_path));
  std::string relative = url_path.substr(1);
  if (relative.empty() || relative.back() == '/') relative += "index.html";
  const std::filesystem::path rel(relative);
  for (const auto& part : rel)
    if (part == "..") return fail(Errc::invalid_argument, fmt::format("the path '{}' leaves the served folder", url_path));
  std::error_code ec;
  const auto root_real = std::filesystem::weakly_canonical(root, ec);
  const auto file = std::filesystem::weakly_canonical(root / rel, ec);
  if (ec) return fail(Errc::not_found, fmt::format("no file for '{}'", url_path));
  // A link inside the folder must not lead out of it.
  const auto [root_end, _] = std::mismatch(root_real.begin(), root_real.end(), file.begin(), file.end());
  if (root_end != root_real.end()) return fail(Errc::invalid_argument, fmt::format("the path '{}' leaves the served folder", url_path));
  if (!std::filesystem::is_regular_file(file, ec)) return fail(Errc::not_found, fmt::format("no file for '{}'", url_path));
  return file;
}

namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// A header's value as it may appear in a message: printable, at most 80 characters.
std::string printable(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, 80)) out += (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) ? '?' : c;
  return text.size() > 80 ? out + "..." : out;
}

/// The name in a Host header, without its port: "127.0.0.1:8090" -> "127.0.0.1", "[::1]:80" -> "::1".
std::string host_name(std::string_view host) {
  if (!host.empty() && host.front() == '[') {
    const auto close = host.find(']');
    return std::string(host.substr(1, close == std::string_view::npos ? std::string_view::npos : close - 1));
  }
  return std::string(host.substr(0, host.find(':')));
}

}  // namespace

std::optional<Refusal> refuse_request(const WebServerOptions& options, const RequestHeaders& headers) {
  if (headers.host) {
    const std::string name = lower(host_name(*headers.host));
    boost::system::error_code ec;
    (void)boost::asio::ip::make_address(name, ec);
    const bool listed = std::any_of(options.allowed_hosts.begin(), options.allowed_hosts.end(), [&](const auto& h) { return lower(h) == name; });
    if (ec && name != "localhost" && !listed)
      return Refusal{403, fmt::format("Host '{}' is not a name this server answers to (an IP address, localhost, or a name given with "
                                      "--allow-host); a page whose name was made to point here is refused",
                                      printable(*headers.host))};
  }
  if (headers.origin) {
    const std::string origin = lower(*headers.origin);
    const bool own = headers.host && origin == "http://" + lower(*headers.host);
    const bool listed =
        std::any_of(options.allowed_origins.begin(), options.allowed_origins.end(), [&](const auto& o) { return lower(o) == origin; });
    if (!own && !listed)
      return Refusal{403, fmt::format("Origin '{}' is not this server's own ({}); pages from elsewhere may not use it (--allow-origin admits one)",
                                      printable(*headers.origin), headers.host ? "http://" + printable(*headers.host) : std::string("no Host given"))};
  }
  if (headers.method != "GET" && headers.method != "HEAD") {
    std::string type = lower(headers.content_type.substr(0, headers.content_type.find(';')));  // the media type, without charset
    type.erase(0, type.find_first_not_of(" \t"));
    type.erase(type.find_last_not_of(" \t") + 1);
    if (type != "application/json")
      return Refusal{415, fmt::format("{} needs Content-Type: application/json, got '{}'", headers.method, printable(headers.content_type))};
  }
  return std::nullopt;
}

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

std::string peer_of(const tcp::socket& socket) {
  boost::system::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  return ec ? std::string("?") : fmt::format("{}:{}", remote.address().to_string(), remote.port());
}

}  // namespace

class WsSession;

struct WebServer::Impl {
  WebServerOptions options;
  std::vector<Route> routes;
  WebEventHandler on_event;
  detail::Listener listener;
  std::uint64_t next_id = 1;
  // Touched on the I/O thread only; `clients()` reads the copy under the mutex.
  std::map<std::uint64_t, std::shared_ptr<WsSession>> sockets;
  mutable std::mutex stats_mutex;
  std::map<std::uint64_t, WebClientStats> stats;

  void emit(const WebEvent& e) const {
    if (on_event) on_event(e);
  }
  Response route(const Request& request) const;
};

/// One WebSocket client: reads commands, writes from a bounded queue. Broadcasts (state, each
/// superseded by the next) are dropped oldest first when the page falls behind; messages for this
/// client alone (replies to its commands) are kept, within a bound of their own.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, std::uint64_t id, WebServer::Impl* server)
      : ws_(std::move(socket)), id_(id), server_(server), peer_(peer_of(beast::get_lowest_layer(ws_).socket())) {}

  void run(http::request<http::string_body> upgrade) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(64u << 10);  // commands are small
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true));
    ws_.async_accept(upgrade, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->finish(fmt::format("WebSocket handshake failed: {}", ec.message()));
      self->server_->sockets[self->id_] = self;
      {
        std::lock_guard lock(self->server_->stats_mutex);
        self->server_->stats[self->id_] = {self->id_, self->peer_, 0, 0};
      }
      self->server_->emit({WebEvent::Kind::connected, self->id_, self->peer_, {}});
      self->read();
    });
  }

  /// On the I/O thread.
  void enqueue(std::shared_ptr<const std::string> text, bool reply) {
    if (closed_) return;
    const std::size_t keep = writing_ ? 1 : 0;  // the message on the wire stays
    const auto same_kind = [&](const Queued& q) { return q.reply == reply; };
    const auto first = queue_.begin() + static_cast<std::ptrdiff_t>(keep);
    if (static_cast<std::size_t>(std::count_if(first, queue_.end(), same_kind)) >= server_->options.queue_messages) {
      queue_.erase(std::find_if(first, queue_.end(), same_kind));  // the oldest of its kind
      std::lock_guard lock(server_->stats_mutex);
      ++server_->stats[id_].dropped;
    }
    queue_.push_back(Queued{std::move(text), reply});
    if (!writing_) write_next();
  }

  void close(const std::string& reason) {
    if (closed_) return;
    ws_.async_close(websocket::close_code::going_away, [self = shared_from_this(), reason](beast::error_code) { self->finish(reason); });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        if (ec == websocket::error::closed) return self->finish("closed by the page");
        return self->finish(ec.message());
      }
      std::string text = beast::buffers_to_string(self->buffer_.data());
      self->buffer_.consume(self->buffer_.size());
      self->server_->emit({WebEvent::Kind::message, self->id_, self->peer_, std::move(text)});
      self->read();
    });
  }

  void write_next() {
    if (queue_.empty() || closed_) {
      writing_ = false;
      return;
    }
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(*queue_.front().text), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->finish(fmt::format("write failed: {}", ec.message()));
      self->queue_.pop_front();
      {
        std::lock_guard lock(self->server_->stats_mutex);
        ++self->server_->stats[self->id_].sent;
      }
      self->write_next();
    });
  }

  void finish(const std::string& reason) {
    if (closed_) return;
    closed_ = true;
    // A write on the wire still reads its message: keep that one alive until the session goes.
    queue_.erase(queue_.begin() + (writing_ && !queue_.empty() ? 1 : 0), queue_.end());
    const bool registered = server_->sockets.erase(id_) > 0;
    {
      std::lock_guard lock(server_->stats_mutex);
      server_->stats.erase(id_);
    }
    if (registered) server_->emit({WebEvent::Kind::closed, id_, peer_, reason});
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::uint64_t id_;
  WebServer::Impl* server_;
  std::string peer_;
  beast::flat_buffer buffer_;
  struct Queued {
    std::shared_ptr<const std::string> text;
    bool reply = false;
  };
  std::deque<Queued> queue_;
  bool writing_ = false;
  bool closed_ = false;
};

namespace {

/// One HTTP connection: reads requests (keep-alive), answers from the routes or the folder, and
/// hands a WebSocket upgrade to a WsSession.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, WebServer::Impl* server) : stream_(std::move(socket)), server_(server) {}

  void read() {
    parser_.emplace();
    parser_->body_limit(server_->options.max_request_body_bytes);
    stream_.expires_after(std::chrono::seconds(60));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec == http::error::end_of_stream || ec == asio::error::eof || ec == beast::error::timeout) return self->shut();
      if (ec) {
        self->server_->emit({WebEvent::Kind::http_error, 0, peer_of(self->stream_.socket()), fmt::format("bad request: {}", ec.message())});
        return self->reply(Response::error(400, fmt::format("bad request: {}", ec.message())), false);
      }
      self->handle(self->parser_->release());
    });
  }

 private:
  void handle(http::request<http::string_body> request) {
    const std::string target(request.target());
    const auto q = target.find('?');
    const std::string path = target.substr(0, q);
    RequestHeaders headers{std::string(request.method_string()), std::nullopt, std::nullopt, std::string(request[http::field::content_type])};
    if (const auto it = request.find(http::field::host); it != request.end()) headers.host = std::string(it->value());
    if (const auto it = request.find(http::field::origin); it != request.end()) headers.origin = std::string(it->value());
    if (auto refusal = refuse_request(server_->options, headers)) {
      server_->emit({WebEvent::Kind::http_error, 0, peer_of(stream_.socket()),
                     fmt::format("refused {} {}: {}", headers.method, printable(path), refusal->reason)});
      return reply(Response::error(refusal->status, refusal->reason), false);
    }
    if (websocket::is_upgrade(request)) {
      if (path != server_->options.websocket_path) return reply(Response::error(404, fmt::format("no WebSocket at '{}'", path)), false);
      if (server_->sockets.size() >= server_->options.max_websocket_clients)
        return reply(Response::error(503, fmt::format("{} viewers are connected, the most this server takes", server_->sockets.size())), false);
      stream_.expires_never();
      auto ws = std::make_shared<WsSession>(stream_.release_socket(), server_->next_id++, server_);
      ws->run(std::move(request));
      return;
    }
    Request r{std::string(request.method_string()), path, q == std::string::npos ? "" : target.substr(q + 1), std::move(request.body())};
    reply(server_->route(r), request.keep_alive());
  }

  void reply(Response response, bool keep_alive) {
    body_ = response.body ? response.body : std::make_shared<const std::string>();
    auto res = std::make_shared<http::response<http::span_body<const char>>>();
    res->result(response.status);
    res->version(11);
    res->set(http::field::server, "ignav");
    res->set(http::field::content_type, response.content_type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(keep_alive);
    res->body() = http::span_body<const char>::value_type(body_->data(), body_->size());
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res, keep_alive](beast::error_code ec, std::size_t) {
      if (ec || !keep_alive) return self->shut();
      self->read();
    });
  }

  void shut() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
  }

  beast::tcp_stream stream_;
  WebServer::Impl* server_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<const std::string> body_;
};

}  // namespace

Response WebServer::Impl::route(const Request& request) const {
  bool path_known = false;
  for (const auto& r : routes) {
    if (r.path != request.path) continue;
    path_known = true;
    if (r.method != request.method) continue;
    try {
      return r.handler(request);
    } catch (const std::exception& e) {  // a handler's bug answers this request, and the server goes on
      return Response::error(500, fmt::format("internal error in {} {}: {}", request.method, request.path, e.what()));
    }
  }
  if (path_known) return Response::error(405, fmt::format("{} is not allowed on {}", request.method, request.path));
  if (request.method != "GET" && request.method != "HEAD") return Response::error(404, fmt::format("no route {} {}", request.method, request.path));
  auto file = resolve_static(options.static_root, request.path);
  if (!file) return Response::error(file.error().code == Errc::not_found ? 404 : 400, file.error().message);
  std::ifstream in(*file, std::ios::binary);
  std::ostringstream data;
  data << in.rdbuf();
  if (!in) return Response::error(500, fmt::format("could not read {}", file->string()));
  return Response::bytes(std::make_shared<const std::string>(std::move(data).str()), content_type_for(*file));
}

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WebServer::~WebServer() { stop(); }

Result<std::unique_ptr<WebServer>> WebServer::start(const WebServerOptions& options, std::vector<Route> routes, WebEventHandler on_event) {
  std::error_code fs_ec;
  if (!std::filesystem::is_directory(options.static_root, fs_ec))
    return fail(Errc::not_found, fmt::format("the viewer's folder '{}' does not exist (is the web viewer built?)", options.static_root.string()));
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->routes = std::move(routes);
  impl->on_event = std::move(on_event);
  if (auto ok = impl->listener.listen(options.bind_address, options.port, "the viewer"); !ok) return std::unexpected(ok.error());
  Impl* raw = impl.get();
  raw->listener.run([raw](tcp::socket socket) { std::make_shared<HttpSession>(std::move(socket), raw)->read(); });
  return std::unique_ptr<WebServer>(new WebServer(std::move(impl)));
}

std::uint16_t WebServer::port() const { return impl_->listener.port(); }

void WebServer::broadcast(std::shared_ptr<const std::string> text) {
  if (impl_->listener.stopped()) return;
  asio::post(impl_->listener.io(), [impl = impl_.get(), text = std::move(text)] {
    // Copy first: a failed write can remove its session from the map.
    std::vector<std::shared_ptr<WsSession>> all;
    for (const auto& [id, s] : impl->sockets) all.push_back(s);
    for (const auto& s : all) s->enqueue(text, false);
  });
}

void WebServer::send(std::uint64_t client, std::shared_ptr<const std::string> text) {
  if (impl_->listener.stopped()) return;
  asio::post(impl_->listener.io(), [impl = impl_.get(), client, text = std::move(text)] {
    const auto it = impl->sockets.find(client);
    if (it != impl->sockets.end()) it->second->enqueue(text, true);
  });
}

std::vector<WebClientStats> WebServer::clients() const {
  std::lock_guard lock(impl_->stats_mutex);
  std::vector<WebClientStats> out;
  for (const auto& [id, s] : impl_->stats) out.push_back(s);
  return out;
}

void WebServer::stop() {
  if (!impl_) return;
  // The close frames go out before the loop ends (pending HTTP sessions end with it).
  impl_->listener.stop([impl = impl_.get()] {
    std::vector<std::shared_ptr<WsSession>> all;
    for (const auto& [id, s] : impl->sockets) all.push_back(s);
    for (const auto& s : all) s->close("the server stopped");
  });
}

}  // namespace ignav::streaming::web
