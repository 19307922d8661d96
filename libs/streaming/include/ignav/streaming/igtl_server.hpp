// SPDX-License-Identifier: BSD-3-Clause
// An OpenIGTLink server (port 18944 by default, loopback unless told otherwise) and client over
// TCP, on their own I/O thread (Boost.Asio).
//
// Sending never waits for the network: each client has its own bounded queue, and when a slow or
// stalled client's queue is full its oldest messages are dropped (counted), so neither tracking nor
// the other clients are delayed. Received messages are checked (header, size limit, CRC, known
// type); a malformed one closes that connection with the reason, reported through the event
// callback, and the server keeps serving the others. The library never logs: the app does, from
// the callback.
//
// Memory follows the bytes that came, not what a header claims: a body is read in pieces of at
// most 64 KiB, each taken from one budget shared by all clients (max_receive_bytes), so a header
// that claims 100 MB and sends nothing costs nothing, and clients that do send cannot together
// hold more than the budget (the one that would exceed it is closed, saying so).
//
// A client that only listens (3D Slicer) is never dropped for sending nothing. When max_clients
// are connected, a new client makes room by closing the one that has been stalled longest: a write
// to it pending (the kernel's buffer full, nothing read) for at least evict_stalled_after. Without
// such a client the new one is refused. Both are reported as closed events with the reason.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ignav/core/result.hpp"
#include "ignav/streaming/igtl.hpp"

namespace ignav::streaming::igtl {

struct ConnectionEvent {
  enum class Kind { connected, message, closed };
  Kind kind = Kind::connected;
  std::uint64_t client = 0;  ///< the server's id for the connection (0 on a client)
  std::string peer;          ///< address:port
  std::string reason;        ///< closed: why (peer closed, or what was malformed)
  Message message;           ///< message: as decoded
};
using EventHandler = std::function<void(const ConnectionEvent&)>;

struct ServerOptions {
  std::string bind_address = "127.0.0.1";  ///< "0.0.0.0" to serve other machines
  std::uint16_t port = kDefaultPort;       ///< 0: any free port (see Server::port)
  std::size_t queue_messages = 1024;       ///< per client; the oldest are dropped beyond this
  std::size_t max_clients = 64;
  /// The kernel's send buffer per client (0: the system's, which grows to megabytes): smaller
  /// bounds how stale a slow client's data can get before the queue starts dropping.
  int send_buffer_bytes = 0;
  DecodeLimits limits;
  bool accept_unknown_types = false;  ///< otherwise an unknown message type closes the connection
  std::uint64_t max_receive_bytes = 512ull << 20;  ///< message bodies being received, all clients together
  std::chrono::milliseconds evict_stalled_after{2000};  ///< a client stalled this long may make room for a new one
};

struct ClientStats {
  std::uint64_t client = 0;
  std::string peer;
  std::uint64_t sent = 0;     ///< messages written to the socket
  std::uint64_t dropped = 0;  ///< oldest messages dropped from a full queue
  std::size_t queued = 0;
  std::chrono::steady_clock::duration stalled{0};  ///< how long a write to it has been pending (0: none)
};

class Server {
 public:
  /// Binds and starts serving. Errc::device when the address cannot be bound (in use, not local).
  /// `on_event` is called from the server's I/O thread; keep it short.
  [[nodiscard]] static Result<std::unique_ptr<Server>> start(const ServerOptions& options, EventHandler on_event = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  [[nodiscard]] std::uint16_t port() const;
  /// Queues an encoded message for every connected client; returns at once.
  void broadcast(std::shared_ptr<const Bytes> message);
  /// Queues a message for one client; false when it is not connected.
  bool send(std::uint64_t client, std::shared_ptr<const Bytes> message);
  [[nodiscard]] std::vector<ClientStats> clients() const;
  /// Closes every connection and the listener; idempotent (the destructor calls it).
  void stop();

  struct Impl;

 private:
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class Client {
 public:
  /// Connects (within `timeout`). Errc::device when refused or unreachable, Errc::timeout.
  [[nodiscard]] static Result<std::unique_ptr<Client>> connect(const std::string& host, std::uint16_t port, EventHandler on_event,
                                                               std::chrono::milliseconds timeout = std::chrono::seconds(5),
                                                               const DecodeLimits& limits = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Queues a message; false once the connection is closed.
  bool send(std::shared_ptr<const Bytes> message);
  [[nodiscard]] bool connected() const;
  void close();

  struct Impl;

 private:
  explicit Client(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::streaming::igtl
