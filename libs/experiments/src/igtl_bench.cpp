// SPDX-License-Identifier: BSD-3-Clause
// OpenIGTLink on loopback, ours against the reference library's server socket in the same run. A
// receiver thread reads whole messages with blocking reads and stamps each on arrival; the sender
// stamps each before it encodes the tracking frame. Same process, one clock.
#include "ignav/experiments/igtl_bench.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <utility>  // before Boost.Asio 1.74, whose awaitable.hpp needs std::exchange

#include <boost/asio.hpp>
#include <fmt/format.h>
#include <igtlServerSocket.h>
#include <igtlTransformMessage.h>

#include "ignav/streaming/igtl_server.hpp"
#include "ignav/streaming/tracking_messages.hpp"

namespace ignav::experiments {
namespace {

using nlohmann::json;
using Steady = std::chrono::steady_clock;
namespace asio = boost::asio;
namespace igtl = streaming::igtl;

/// Reads messages until `expected` have arrived or the peer closes; arrival time by sequence
/// number (the transform's x translation).
struct Receiver {
  std::vector<Steady::time_point> arrived;
  std::atomic<std::size_t> count{0};
  std::thread thread;
  std::atomic<bool> connected{false};

  void start(std::uint16_t port, std::size_t expected) {
    arrived.assign(expected, Steady::time_point{});
    thread = std::thread([this, port, expected] {
      asio::io_context io;
      asio::ip::tcp::socket s(io);
      boost::system::error_code ec;
      for (int attempt = 0; attempt < 200; ++attempt) {
        s.connect({asio::ip::make_address("127.0.0.1"), port}, ec);
        if (!ec) break;
        s.close();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      if (ec) return;
      s.set_option(asio::ip::tcp::no_delay(true), ec);
      connected = true;
      std::array<std::uint8_t, igtl::kHeaderSize> header{};
      igtl::Bytes body;
      while (count < expected) {
        asio::read(s, asio::buffer(header), ec);
        if (ec) return;
        const auto h = igtl::decode_header(header);
        if (!h) return;
        body.resize(static_cast<std::size_t>(h->body_size));
        asio::read(s, asio::buffer(body), ec);
        if (ec) return;
        const auto now = Steady::now();
        const auto m = igtl::decode_body(*h, body);
        if (!m) return;
        const auto T = igtl::decode_transform(m->content);
        if (!T) continue;
        const auto seq = static_cast<std::size_t>((*T)(0, 3));
        if (seq < expected) arrived[seq] = now;
        ++count;
      }
    });
  }
  void join() {
    if (thread.joinable()) thread.join();
  }
};

TrackingFrame frame_with(std::size_t seq) {
  TrackingFrame f;
  f.tracker = FrameId{"Reference"};
  ToolPose p;
  p.tool = FrameId{"StylusTip"};
  p.T_tracker_tool.translation() = Eigen::Vector3d(static_cast<double>(seq), 20, 30);
  f.tools.push_back(p);
  return f;
}

struct Latency {
  double p50_us = 0, p99_us = 0, max_us = 0;
  std::size_t received = 0;
};

Latency summarize(const std::vector<Steady::time_point>& sent, const Receiver& r) {
  std::vector<double> us;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    if (r.arrived[i] != Steady::time_point{}) us.push_back(std::chrono::duration<double, std::micro>(r.arrived[i] - sent[i]).count());
  }
  Latency l;
  l.received = us.size();
  if (us.empty()) return l;
  std::sort(us.begin(), us.end());
  l.p50_us = us[us.size() / 2];
  l.p99_us = us[static_cast<std::size_t>(0.99 * static_cast<double>(us.size() - 1))];
  l.max_us = us.back();
  return l;
}

/// Paced sends at `rate_hz`, each stamped before encoding; `send` encodes and sends one frame.
template <class Send>
std::vector<Steady::time_point> paced(std::size_t n, double rate_hz, Send send) {
  std::vector<Steady::time_point> sent(n);
  const auto start = Steady::now();
  for (std::size_t i = 0; i < n; ++i) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(static_cast<double>(i) / rate_hz)));
    sent[i] = Steady::now();
    send(i);
  }
  return sent;
}

/// Ours: latency at the tracking rate.
Result<void> ours_latency(const IgtlBenchOptions& o, json& out) {
  igtl::ServerOptions so;
  so.port = 0;
  so.queue_messages = 1 << 20;  // the flood measures throughput, not the drop policy
  auto server = igtl::Server::start(so);
  if (!server) return std::unexpected(server.error());
  const auto send = [&](std::size_t i) {
    auto m = igtl::tracking_messages(frame_with(i), {.header_version = 1, .wall_time_s = 0});
    (*server)->broadcast(std::make_shared<const igtl::Bytes>(std::move(m->front())));
  };
  Receiver r;
  r.start((*server)->port(), o.messages);
  while (!r.connected) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  while ((*server)->clients().empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto sent = paced(o.messages, o.rate_hz, send);
  for (int k = 0; k < 2000 && r.count < o.messages; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  (*server)->stop();
  r.join();
  const Latency l = summarize(sent, r);
  out["latency_us"] = {{"p50", l.p50_us}, {"p99", l.p99_us}, {"max", l.max_us}, {"received", l.received}};
  return {};
}

/// Ours: a flood to one client, as fast as it goes.
Result<void> ours_flood(const IgtlBenchOptions& o, json& out) {
  igtl::ServerOptions so;
  so.port = 0;
  so.queue_messages = 1 << 22;
  auto server = igtl::Server::start(so);
  if (!server) return std::unexpected(server.error());
  Receiver r;
  r.start((*server)->port(), o.flood);
  while ((*server)->clients().empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto start = Steady::now();
  for (std::size_t i = 0; i < o.flood; ++i) {
    auto m = igtl::tracking_messages(frame_with(i), {.header_version = 1, .wall_time_s = 0});
    (*server)->broadcast(std::make_shared<const igtl::Bytes>(std::move(m->front())));
  }
  r.join();
  const double s = std::chrono::duration<double>(Steady::now() - start).count();
  out["flood_messages_per_s"] = static_cast<double>(r.count) / s;
  out["flood_received"] = r.count.load();
  return {};
}

/// Ours: many clients at the tracking rate.
Result<void> ours_clients(const IgtlBenchOptions& o, json& out) {
  igtl::ServerOptions so;
  so.port = 0;
  auto server = igtl::Server::start(so);
  if (!server) return std::unexpected(server.error());
  std::vector<std::unique_ptr<Receiver>> rs;
  const std::size_t n = static_cast<std::size_t>(o.clients_rate_hz * o.clients_seconds);
  for (int c = 0; c < o.clients; ++c) {
    rs.push_back(std::make_unique<Receiver>());
    rs.back()->start((*server)->port(), n);
  }
  while ((*server)->clients().size() < static_cast<std::size_t>(o.clients)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  double longest_send_us = 0;
  const auto sent = paced(n, o.clients_rate_hz, [&](std::size_t i) {
    const auto t0 = Steady::now();
    auto m = igtl::tracking_messages(frame_with(i), {.header_version = 1, .wall_time_s = 0});
    (*server)->broadcast(std::make_shared<const igtl::Bytes>(std::move(m->front())));
    longest_send_us = std::max(longest_send_us, std::chrono::duration<double, std::micro>(Steady::now() - t0).count());
  });
  for (int k = 0; k < 2000; ++k) {
    bool all = true;
    for (auto& r : rs) all = all && r->count >= n;
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  (*server)->stop();
  double worst_p99 = 0;
  std::size_t least = n;
  for (auto& r : rs) {
    r->join();
    const Latency l = summarize(sent, *r);
    worst_p99 = std::max(worst_p99, l.p99_us);
    least = std::min(least, l.received);
  }
  out["clients"] = {{"clients", o.clients}, {"rate_hz", o.clients_rate_hz}, {"sent", n}, {"least_received", least},
                            {"worst_p99_us", worst_p99}, {"longest_send_call_us", longest_send_us}};
  return {};
}

/// The reference library's server socket: the same latency and flood, sending synchronously.
Result<json> reference_server(const IgtlBenchOptions& o) {
  auto server = ::igtl::ServerSocket::New();
  int port = 0;
  for (int candidate = 28944; candidate < 29944 && port == 0; ++candidate) {
    if (server->CreateServer(candidate) == 0) port = candidate;
  }
  if (port == 0) return fail(Errc::device, "the reference server could not bind any port in 28944..29943");
  const auto run_peer = [&](std::size_t n, double rate_hz, bool flood, json& slot) {
    Receiver r;
    r.start(static_cast<std::uint16_t>(port), n);
    ::igtl::Socket::Pointer client;
    for (int k = 0; k < 1000 && !client; ++k) client = server->WaitForConnection(10);
    if (!client) return;
    auto msg = ::igtl::TransformMessage::New();
    msg->SetDeviceName("StylusTipToReference");
    const auto send = [&](std::size_t i) {
      ::igtl::Matrix4x4 m;
      ::igtl::IdentityMatrix(m);
      m[0][3] = static_cast<float>(i);
      m[1][3] = 20;
      m[2][3] = 30;
      msg->SetMatrix(m);
      msg->Pack();
      client->Send(msg->GetPackPointer(), msg->GetPackSize());
    };
    if (flood) {
      const auto start = Steady::now();
      for (std::size_t i = 0; i < n; ++i) send(i);
      r.join();
      slot["flood_messages_per_s"] = static_cast<double>(r.count) / std::chrono::duration<double>(Steady::now() - start).count();
    } else {
      const auto sent = paced(n, rate_hz, send);
      r.join();
      const Latency l = summarize(sent, r);
      slot["latency_us"] = {{"p50", l.p50_us}, {"p99", l.p99_us}, {"max", l.max_us}, {"received", l.received}};
    }
    client->CloseSocket();
  };
  json peer;
  run_peer(o.messages, o.rate_hz, false, peer);
  run_peer(o.flood, 0, true, peer);
  server->CloseSocket();
  return peer;
}

}  // namespace

Result<json> run_igtl_bench(const IgtlBenchOptions& o) {
  json out;
  json ours;
  for (const auto run : {ours_latency, ours_flood, ours_clients})
    if (auto ok = run(o, ours); !ok) return std::unexpected(ok.error());
  out["ours"] = std::move(ours);
  auto peer = reference_server(o);
  if (!peer) return std::unexpected(peer.error());
  out["reference"] = std::move(*peer);
  if (out["reference"].contains("latency_us")) {
    out["p99_ratio"] = out["ours"]["latency_us"]["p99"].get<double>() / out["reference"]["latency_us"]["p99"].get<double>();
  }
  if (out["reference"].contains("flood_messages_per_s")) {
    out["flood_ratio"] = out["ours"]["flood_messages_per_s"].get<double>() / out["reference"]["flood_messages_per_s"].get<double>();
  }
  return out;
}

}  // namespace ignav::experiments
