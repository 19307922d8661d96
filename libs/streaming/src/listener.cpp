// SPDX-License-Identifier: BSD-3-Clause
#include "listener.hpp"

#include <fmt/format.h>

namespace ignav::streaming::detail {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

Listener::~Listener() {
  stop({});
}

Result<void> Listener::listen(const std::string& bind_address, std::uint16_t port, std::string_view what) {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(bind_address, ec);
  if (ec) return fail(Errc::invalid_argument, fmt::format("bind address '{}' is not an IP address: {}", bind_address, ec.message()));
  const tcp::endpoint endpoint(address, port);
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return fail(Errc::device, fmt::format("cannot serve {} on {}:{}: {}", what, bind_address, port, ec.message()));
  return {};
}

void Listener::accept() {
  acceptor_.async_accept([this](const boost::system::error_code& ec, tcp::socket socket) {
    if (ec) {
      if (ec != asio::error::operation_aborted && !stopped_) accept();
      return;
    }
    on_accept_(std::move(socket));
    accept();
  });
}

void Listener::run(OnAccept on_accept) {
  on_accept_ = std::move(on_accept);
  accept();
  thread_ = std::thread([this] { io_.run(); });
}

std::uint16_t Listener::port() const {
  boost::system::error_code ec;
  const auto endpoint = acceptor_.local_endpoint(ec);
  return ec ? 0 : endpoint.port();
}

bool Listener::stop(const std::function<void()>& close_all) {
  if (stopped_.exchange(true)) return false;
  if (!thread_.joinable()) return true;  // never ran
  asio::post(io_, [this, close_all] {
    boost::system::error_code ignored;
    acceptor_.close(ignored);
    if (close_all) close_all();
  });
  // Let the closes run (their writes and close frames go out), then end the loop.
  asio::post(io_, [this] { asio::post(io_, [this] { io_.stop(); }); });
  thread_.join();
  return true;
}

}  // namespace ignav::streaming::detail
