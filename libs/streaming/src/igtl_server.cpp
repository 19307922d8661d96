// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/igtl_server.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <boost/asio.hpp>
#include <fmt/format.h>

#include "listener.hpp"

namespace ignav::streaming::igtl {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

/// The bytes of message bodies being received, across a server's connections.
struct ReceiveBudget {
  std::uint64_t limit = 0;
  std::atomic<std::uint64_t> used{0};
  bool take(std::uint64_t bytes) {
    std::uint64_t now = used.load();
    do {
      if (now + bytes > limit) return false;
    } while (!used.compare_exchange_weak(now, now + bytes));
    return true;
  }
  void give(std::uint64_t bytes) { used -= bytes; }
};

constexpr std::size_t kBodyChunkBytes = 64u << 10;

/// One TCP connection: reads and checks messages, writes from a bounded queue. Used by the server
/// (one per client) and by the client.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  struct Settings {
    std::size_t queue_messages = 1024;
    DecodeLimits limits;
    bool accept_unknown_types = false;
    int send_buffer_bytes = 0;
    std::shared_ptr<ReceiveBudget> budget;  ///< shared by a server's connections; none on a client
  };

  Connection(tcp::socket socket, std::uint64_t id, Settings settings, EventHandler handler, std::function<void(std::uint64_t)> on_closed)
      : socket_(std::move(socket)), id_(id), settings_(settings), handler_(std::move(handler)), on_closed_(std::move(on_closed)) {
    boost::system::error_code ec;
    const auto remote = socket_.remote_endpoint(ec);
    peer_ = ec ? std::string("?") : fmt::format("{}:{}", remote.address().to_string(), remote.port());
    socket_.set_option(tcp::no_delay(true), ec);  // small tracking messages must not wait for Nagle
    if (settings_.send_buffer_bytes > 0) socket_.set_option(asio::socket_base::send_buffer_size(settings_.send_buffer_bytes), ec);
  }

  void start() {
    emit({ConnectionEvent::Kind::connected, id_, peer_, {}, {}});
    read_header();
  }

  /// Thread-safe; never blocks on the network. When nothing is queued or being written, the
  /// message goes straight to the kernel from the caller's thread (a non-blocking send on the
  /// socket's descriptor, serialised with the I/O thread's writes by the mutex): no thread hop for
  /// the common case of a client that keeps up. What the kernel does not take is queued.
  bool enqueue(std::shared_ptr<const Bytes> message) {
    std::lock_guard lock(mutex_);
    if (closed_) return false;
    // Straight to the kernel at tracking rates; at flood rates (the last direct send under 50 us
    // ago) through the queue, whose writes gather many messages into few segments.
    const auto now = std::chrono::steady_clock::now();
    const bool flooding = now - last_direct_ < std::chrono::microseconds(50);
    if (!writing_ && queue_.empty() && !flooding) {
      last_direct_ = now;
      const ssize_t n = ::send(socket_.native_handle(), message->data(), message->size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n == static_cast<ssize_t>(message->size())) {
        ++sent_;
        return true;
      }
      if (n > 0) {  // the kernel took part: the rest goes first, through the I/O thread (and is counted then)
        message = std::make_shared<const Bytes>(message->begin() + n, message->end());
        tail_queued_ = true;  // never dropped: the peer has its head
      }
    }
    const std::size_t keep = std::max<std::size_t>(in_flight_, tail_queued_ ? 1 : 0);  // on the wire, or half-sent
    if (queue_.size() >= keep + settings_.queue_messages) {
      queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(keep));  // the oldest not yet on the wire
      ++dropped_;
    }
    queue_.push_back(std::move(message));
    if (!writing_) {
      writing_ = true;
      asio::post(socket_.get_executor(), [self = shared_from_this()] { self->write_next(); });
    }
    return true;
  }

  /// From any thread: closes on the I/O thread.
  void close(std::string reason) {
    asio::post(socket_.get_executor(), [self = shared_from_this(), reason = std::move(reason)] { self->shut(reason); });
  }

  [[nodiscard]] ClientStats stats() const {
    std::lock_guard lock(mutex_);
    const auto stalled = write_started_ ? std::chrono::steady_clock::now() - *write_started_ : std::chrono::steady_clock::duration{0};
    return {id_, peer_, sent_, dropped_, queue_.size(), stalled};
  }
  [[nodiscard]] bool is_open() const {
    std::lock_guard lock(mutex_);
    return !closed_;
  }

 private:
  void emit(const ConnectionEvent& e) const {
    if (handler_) handler_(e);
  }

  void read_header() {
    asio::async_read(socket_, asio::buffer(header_), [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
      if (ec) {
        if (n == 0 && (ec == asio::error::eof || ec == asio::error::connection_reset)) return self->shut("closed by the peer");
        if (ec == asio::error::operation_aborted) return;
        return self->shut(n > 0 ? fmt::format("truncated header: the connection ended after {} of {} header bytes", n, kHeaderSize)
                                : ec.message());
      }
      self->on_header();
    });
  }

  void on_header() {
    auto header = decode_header(header_);
    if (!header) return shut(header.error().message);
    if (auto ok = check_body_size(*header, settings_.limits); !ok) return shut(ok.error().message);
    if (!settings_.accept_unknown_types && !is_known_type(header->type)) return shut(fmt::format("unknown message type '{}'", header->type));
    pending_ = *header;
    body_.clear();
    read_body();
  }

  /// The body in pieces, the buffer growing with the bytes that came (a header's claim alone costs
  /// nothing), each piece taken from the server's budget first.
  void read_body() {
    const std::size_t have = body_.size();
    const auto want = static_cast<std::size_t>(pending_.body_size);
    if (have == want) return on_body();
    const std::size_t piece = std::min(want - have, kBodyChunkBytes);
    if (settings_.budget && !settings_.budget->take(piece))
      return shut(fmt::format("the server's {} MiB for messages being received is in use (this {} of {} bytes had come); closed",
                              settings_.budget->limit >> 20, pending_.type, have));
    held_ += piece;
    body_.resize(have + piece);
    asio::async_read(socket_, asio::buffer(body_.data() + have, piece), [self = shared_from_this(), have](const boost::system::error_code& ec, std::size_t n) {
      if (ec) {
        if (ec == asio::error::operation_aborted) return;
        return self->shut(fmt::format("the connection ended mid-message: {} of {} body bytes of {}", have + n, self->pending_.body_size,
                                      self->pending_.type));
      }
      self->read_body();
    });
  }

  void on_body() {
    auto message = decode_body(pending_, body_, settings_.limits);
    release_body();
    if (!message) return shut(message.error().message);
    emit({ConnectionEvent::Kind::message, id_, peer_, {}, std::move(*message)});
    read_header();
  }

  void release_body() {
    if (settings_.budget) settings_.budget->give(held_);
    held_ = 0;
    if (body_.capacity() > kBodyChunkBytes) Bytes().swap(body_);  // a large message's memory goes back
    body_.clear();
  }

  void write_next() {
    std::vector<asio::const_buffer> buffers;
    {
      std::lock_guard lock(mutex_);
      if (closed_ || queue_.empty()) {
        writing_ = false;
        return;
      }
      in_flight_ = std::min<std::size_t>(queue_.size(), 64);  // gathered into one write
      for (std::size_t i = 0; i < in_flight_; ++i) buffers.push_back(asio::buffer(*queue_[i]));
      write_started_ = std::chrono::steady_clock::now();
    }
    asio::async_write(socket_, buffers, [self = shared_from_this()](const boost::system::error_code& ec, std::size_t) {
      {
        std::lock_guard lock(self->mutex_);
        self->queue_.erase(self->queue_.begin(), self->queue_.begin() + static_cast<std::ptrdiff_t>(self->in_flight_));
        self->tail_queued_ = false;  // a half-sent message is always the first written
        if (!ec) self->sent_ += self->in_flight_;
        self->in_flight_ = 0;
        self->write_started_.reset();
      }
      if (ec) {
        if (ec != asio::error::operation_aborted) self->shut(fmt::format("write failed: {}", ec.message()));
        return;
      }
      self->write_next();
    });
  }

  void shut(const std::string& reason) {
    {
      std::lock_guard lock(mutex_);
      if (closed_) return;
      closed_ = true;
    }
    boost::system::error_code ignored;
    socket_.shutdown(tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
    release_body();
    if (on_closed_) on_closed_(id_);  // first, so that whoever hears the event sees it closed
    emit({ConnectionEvent::Kind::closed, id_, peer_, reason, {}});
  }

  tcp::socket socket_;
  std::uint64_t id_;
  Settings settings_;
  EventHandler handler_;
  std::function<void(std::uint64_t)> on_closed_;
  std::string peer_;
  std::array<std::uint8_t, kHeaderSize> header_{};
  Header pending_;
  Bytes body_;
  std::uint64_t held_ = 0;  ///< bytes of the budget this connection holds (I/O thread only)
  std::optional<std::chrono::steady_clock::time_point> write_started_;  ///< an async write pending since
  mutable std::mutex mutex_;
  std::deque<std::shared_ptr<const Bytes>> queue_;
  std::size_t in_flight_ = 0;
  bool writing_ = false;
  bool closed_ = false;
  std::chrono::steady_clock::time_point last_direct_{};
  bool tail_queued_ = false;  ///< the queue's front is the rest of a message partly sent directly
  std::uint64_t sent_ = 0, dropped_ = 0;
};

}  // namespace

// ------------------------------------------------------------------------------------------------
// Server
// ------------------------------------------------------------------------------------------------

struct Server::Impl {
  ServerOptions options;
  EventHandler handler;
  detail::Listener listener;
  mutable std::mutex mutex;
  std::map<std::uint64_t, std::shared_ptr<Connection>> connections;
  std::uint64_t next_id = 1;
  std::shared_ptr<ReceiveBudget> budget = std::make_shared<ReceiveBudget>();

  /// On the I/O thread: a new client, within max_clients (room is made by dropping the client
  /// stalled longest, if one has been stalled long enough).
  void admit(tcp::socket socket) {
    std::shared_ptr<Connection> c;
    {
      std::lock_guard lock(mutex);
      if (connections.size() >= options.max_clients) {
        // Room is made by closing the client stalled longest, if one has been for long enough.
        std::shared_ptr<Connection> victim;
        ClientStats worst;
        for (const auto& [id, other] : connections) {
          const ClientStats st = other->stats();
          if (st.stalled >= options.evict_stalled_after && st.stalled > worst.stalled) {
            worst = st;
            victim = other;
          }
        }
        if (!victim) {
          boost::system::error_code ignored;
          socket.close(ignored);
          if (handler)
            handler({ConnectionEvent::Kind::closed, 0, "",
                     fmt::format("refused a new client: already {} clients, none stalled for {} ms or more", options.max_clients,
                                 options.evict_stalled_after.count()),
                     {}});
          return;
        }
        connections.erase(worst.client);  // now, so the new client fits; the close runs on this thread next
        victim->close(fmt::format("dropped to make room for a new client: it had read nothing for {:.1f} s ({} messages queued, {} dropped)",
                                  std::chrono::duration<double>(worst.stalled).count(), worst.queued, worst.dropped));
      }
      const std::uint64_t id = next_id++;
      c = std::make_shared<Connection>(std::move(socket), id,
                                       Connection::Settings{options.queue_messages, options.limits, options.accept_unknown_types, options.send_buffer_bytes, budget}, handler,
                                       [this](std::uint64_t gone) {
                                         std::lock_guard inner(mutex);
                                         connections.erase(gone);
                                       });
      connections[id] = c;
    }
    c->start();
  }
};

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Server::~Server() { stop(); }

Result<std::unique_ptr<Server>> Server::start(const ServerOptions& options, EventHandler on_event) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->handler = std::move(on_event);
  impl->budget->limit = options.max_receive_bytes;
  if (auto ok = impl->listener.listen(options.bind_address, options.port, "OpenIGTLink"); !ok) return std::unexpected(ok.error());
  Impl* raw = impl.get();
  raw->listener.run([raw](tcp::socket socket) { raw->admit(std::move(socket)); });
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

std::uint16_t Server::port() const { return impl_->listener.port(); }

void Server::broadcast(std::shared_ptr<const Bytes> message) {
  // Under the map's lock (enqueue never takes it, and a closing connection leaves the map only
  // after releasing its own): no copy of the list per message.
  std::lock_guard lock(impl_->mutex);
  for (const auto& [id, c] : impl_->connections) c->enqueue(message);
}

bool Server::send(std::uint64_t client, std::shared_ptr<const Bytes> message) {
  std::shared_ptr<Connection> c;
  {
    std::lock_guard lock(impl_->mutex);
    const auto it = impl_->connections.find(client);
    if (it == impl_->connections.end()) return false;
    c = it->second;
  }
  return c->enqueue(std::move(message));
}

std::vector<ClientStats> Server::clients() const {
  std::vector<ClientStats> out;
  std::lock_guard lock(impl_->mutex);
  for (const auto& [id, c] : impl_->connections) out.push_back(c->stats());
  return out;
}

void Server::stop() {
  if (!impl_) return;
  impl_->listener.stop([impl = impl_.get()] {
    std::vector<std::shared_ptr<Connection>> all;
    {
      std::lock_guard lock(impl->mutex);
      for (const auto& [id, c] : impl->connections) all.push_back(c);
    }
    for (const auto& c : all) c->close("the server stopped");
  });
}

// ------------------------------------------------------------------------------------------------
// Client
// ------------------------------------------------------------------------------------------------

struct Client::Impl {
  asio::io_context io;
  std::thread thread;
  std::shared_ptr<Connection> connection;
  std::atomic<bool> open{false};
};

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::~Client() { close(); }

Result<std::unique_ptr<Client>> Client::connect(const std::string& host, std::uint16_t port, EventHandler on_event,
                                                std::chrono::milliseconds timeout, const DecodeLimits& limits) {
  auto impl = std::make_unique<Impl>();
  tcp::resolver resolver(impl->io);
  boost::system::error_code ec;
  const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
  if (ec) return fail(Errc::device, fmt::format("cannot resolve '{}': {}", host, ec.message()));
  tcp::socket socket(impl->io);
  bool done = false;
  boost::system::error_code connect_ec = asio::error::timed_out;
  asio::async_connect(socket, endpoints, [&](const boost::system::error_code& e, const tcp::endpoint&) {
    connect_ec = e;
    done = true;
  });
  impl->io.run_for(timeout);
  if (!done) return fail(Errc::timeout, fmt::format("no connection to {}:{} within {} ms", host, port, timeout.count()));
  if (connect_ec) return fail(Errc::device, fmt::format("cannot connect to {}:{}: {}", host, port, connect_ec.message()));
  impl->io.restart();
  Impl* raw = impl.get();
  raw->open = true;
  raw->connection = std::make_shared<Connection>(std::move(socket), 0, Connection::Settings{1024, limits, true, 0, nullptr},
                                                 std::move(on_event), [raw](std::uint64_t) { raw->open = false; });
  raw->connection->start();
  raw->thread = std::thread([raw] {
    auto guard = asio::make_work_guard(raw->io);
    raw->io.run();
  });
  return std::unique_ptr<Client>(new Client(std::move(impl)));
}

bool Client::send(std::shared_ptr<const Bytes> message) { return impl_->open && impl_->connection->enqueue(std::move(message)); }
bool Client::connected() const { return impl_->open; }

void Client::close() {
  if (!impl_ || !impl_->thread.joinable()) return;
  impl_->connection->close("closed by this side");
  asio::post(impl_->io, [impl = impl_.get()] { asio::post(impl->io, [impl] { impl->io.stop(); }); });
  impl_->thread.join();
}

}  // namespace ignav::streaming::igtl
