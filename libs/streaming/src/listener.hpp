// SPDX-License-Identifier: BSD-3-Clause
// The skeleton both servers share (OpenIGTLink, the viewer's HTTP and WebSocket): one Asio
// io_context on one I/O thread, an acceptor bound to an address and port, an accept loop, and a
// stop that closes the acceptor and every connection on the I/O thread, lets those closes go out,
// then ends the loop and joins. What a connection does is the server's.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>  // before Boost.Asio 1.74, whose awaitable.hpp needs std::exchange

#include <boost/asio.hpp>

#include "ignav/core/result.hpp"

namespace ignav::streaming::detail {

class Listener {
 public:
  using OnAccept = std::function<void(boost::asio::ip::tcp::socket)>;
  Listener() = default;
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  ~Listener();

  /// Binds and listens. invalid_argument for an address that is not an IP address; device when
  /// the port cannot be had. `what` names the service in the message ("OpenIGTLink", "the viewer").
  Result<void> listen(const std::string& bind_address, std::uint16_t port, std::string_view what);
  /// Starts the I/O thread, accepting until stopped; on_accept runs on the I/O thread.
  void run(OnAccept on_accept);
  [[nodiscard]] std::uint16_t port() const;
  [[nodiscard]] boost::asio::io_context& io() { return io_; }
  [[nodiscard]] bool stopped() const { return stopped_; }
  /// Once: closes the acceptor and runs close_all on the I/O thread, lets the closes run, then
  /// ends the loop and joins the thread. Returns false when it had stopped already.
  bool stop(const std::function<void()>& close_all);

 private:
  void accept();
  boost::asio::io_context io_;
  boost::asio::ip::tcp::acceptor acceptor_{io_};
  std::thread thread_;
  std::atomic<bool> stopped_{false};
  OnAccept on_accept_;
};

}  // namespace ignav::streaming::detail
