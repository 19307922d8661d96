// SPDX-License-Identifier: BSD-3-Clause
// The OpenIGTLink server and client on loopback: many clients receive every message in order; a
// stalled client neither blocks the sender nor delays the others; 1,000 malformed messages each
// close their own connection with the reason while the server keeps serving; the reference
// library's client receives our transforms.
#include "ignav/streaming/igtl_server.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <boost/asio.hpp>
#include <gtest/gtest.h>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlTransformMessage.h>

namespace ignav::streaming::igtl {
namespace {

using namespace std::chrono_literals;

std::shared_ptr<const Bytes> transform_message(const std::string& name, int k) {
  Message m;
  m.header.type = "TRANSFORM";
  m.header.device_name = name;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = k;
  m.content = encode_transform(T);
  return std::make_shared<const Bytes>(*encode_message(m));
}

/// Collects events from the I/O thread and lets a test wait for a condition on them.
struct Inbox {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<ConnectionEvent> events;
  EventHandler handler() {
    return [this](const ConnectionEvent& e) {
      std::lock_guard lock(mutex);
      events.push_back(e);
      cv.notify_all();
    };
  }
  template <class Pred>
  bool wait(Pred pred, std::chrono::milliseconds timeout = 10s) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return pred(events); });
  }
  std::size_t count(ConnectionEvent::Kind kind) {
    std::lock_guard lock(mutex);
    return static_cast<std::size_t>(std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; }));
  }
};

std::size_t messages(const std::vector<ConnectionEvent>& events) {
  return static_cast<std::size_t>(std::count_if(events.begin(), events.end(), [](const auto& e) { return e.kind == ConnectionEvent::Kind::message; }));
}

TEST(IgtlServer, BindsLoopbackByDefaultAndRefusesABusyPort) {
  ServerOptions o;
  o.port = 0;
  auto server = Server::start(o);
  ASSERT_TRUE(server) << server.error().message;
  EXPECT_EQ(ServerOptions{}.bind_address, "127.0.0.1");
  EXPECT_EQ(ServerOptions{}.port, 18944);
  ServerOptions same = o;
  same.port = (*server)->port();
  const auto second = Server::start(same);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, Errc::device);
  ServerOptions bad = o;
  bad.bind_address = "not-an-address";
  EXPECT_FALSE(Server::start(bad));
}

TEST(IgtlServer, EveryClientReceivesEveryMessageInOrder) {
  ServerOptions o;
  o.port = 0;
  Inbox server_events;
  auto server = Server::start(o, server_events.handler());
  ASSERT_TRUE(server);
  std::vector<std::unique_ptr<Inbox>> inboxes;
  std::vector<std::unique_ptr<Client>> clients;
  for (int c = 0; c < 5; ++c) {
    inboxes.push_back(std::make_unique<Inbox>());
    auto client = Client::connect("127.0.0.1", (*server)->port(), inboxes.back()->handler());
    ASSERT_TRUE(client) << client.error().message;
    clients.push_back(std::move(*client));
  }
  ASSERT_TRUE(server_events.wait([](const auto& ev) {
    return std::count_if(ev.begin(), ev.end(), [](const auto& e) { return e.kind == ConnectionEvent::Kind::connected; }) == 5;
  }));
  for (int k = 0; k < 500; ++k) (*server)->broadcast(transform_message("StylusTipToReference", k));
  for (auto& inbox : inboxes) {
    ASSERT_TRUE(inbox->wait([](const auto& ev) { return messages(ev) >= 500; })) << messages(inbox->events);
    int k = 0;
    for (const auto& e : inbox->events) {
      if (e.kind != ConnectionEvent::Kind::message) continue;
      EXPECT_EQ(e.message.header.device_name, "StylusTipToReference");
      EXPECT_EQ((*decode_transform(e.message.content))(0, 3), k++);
    }
  }
  // A client's message reaches the server.
  ASSERT_TRUE(clients[2]->send(transform_message("ReferenceToTracker", 7)));
  ASSERT_TRUE(server_events.wait([](const auto& ev) { return messages(ev) >= 1; }));
  for (const auto& s : (*server)->clients()) EXPECT_EQ(s.dropped, 0u);
}

TEST(IgtlServer, AStalledClientDelaysNeitherTheSenderNorTheOthers) {
  ServerOptions o;
  o.port = 0;
  o.queue_messages = 8192;  // room for a fast client to lag under sanitizers; far too little for a stalled one
  o.send_buffer_bytes = 16384;
  auto server = Server::start(o);
  ASSERT_TRUE(server);
  // A raw socket that connects and never reads: its kernel buffers fill, then its queue.
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket stalled(io);
  stalled.open(boost::asio::ip::tcp::v4());
  stalled.set_option(boost::asio::socket_base::receive_buffer_size(4096));
  stalled.connect({boost::asio::ip::make_address("127.0.0.1"), (*server)->port()});
  Inbox fast;
  auto client = Client::connect("127.0.0.1", (*server)->port(), fast.handler());
  ASSERT_TRUE(client);
  for (int k = 0; k < 500 && (*server)->clients().size() < 2; ++k) std::this_thread::sleep_for(1ms);
  ASSERT_EQ((*server)->clients().size(), 2u);
  // 20,000 messages (2 MB, far beyond what the stalled socket takes) in bursts of 20 per
  // millisecond, as a fast tracker would send them.
  constexpr int kMessages = 20000;
  const auto start = std::chrono::steady_clock::now();
  double longest_broadcast_ms = 0;
  for (int k = 0; k < kMessages; ++k) {
    const auto before = std::chrono::steady_clock::now();
    (*server)->broadcast(transform_message("StylusTipToReference", k));
    longest_broadcast_ms = std::max(longest_broadcast_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - before).count());
    if (k % 20 == 19) std::this_thread::sleep_until(start + std::chrono::milliseconds(k / 20 + 1));
  }
  const double sending_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("longest broadcast call %.3f ms; %d messages sent in %.2f s (paced for 1 s)\n", longest_broadcast_ms, kMessages, sending_s);
  // The sender is not held up: a broadcast only queues (a send that waited on the stalled socket
  // would never return, and one that waited with a timeout would show it here). The bounds are
  // far above this machine's (under 1 ms a call, 1.0 s in all) so that a loaded one passes too.
  EXPECT_LT(longest_broadcast_ms, 250.0);
  EXPECT_LT(sending_s, 4.0);
  // The fast client gets everything (its queue keeps up); the stalled one's queue overflows.
  ASSERT_TRUE(fast.wait([](const auto& ev) { return messages(ev) >= kMessages; }, 30s)) << messages(fast.events);
  std::uint64_t dropped = 0, fast_dropped = 0;
  for (const auto& s : (*server)->clients()) {
    dropped += s.dropped;
    if (s.sent >= static_cast<std::uint64_t>(kMessages)) fast_dropped += s.dropped;
  }
  EXPECT_EQ(fast_dropped, 0u);
  EXPECT_GT(dropped, 10000u) << "the stalled client's oldest messages are dropped, not piled up";  // 20,000 - 8,192 - what the kernel took
  for (const auto& s : (*server)->clients()) EXPECT_LE(s.queued, 8192u + 64u);
}

/// This process's resident memory (Linux), in bytes.
std::uint64_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

/// A header that claims a body of `body_bytes` (CRC irrelevant: the body never comes whole).
Bytes header_claiming(std::uint64_t body_bytes) {
  Message m;
  m.header.type = "IMAGE";
  m.content.assign(16, 0);
  Bytes bytes = *encode_message(m);
  bytes.resize(kHeaderSize);
  for (int i = 0; i < 8; ++i) bytes[42 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(body_bytes >> (8 * (7 - i)));
  return bytes;
}

// The sweep's 20 connections with 58-byte headers claiming 100 MB took the process from 556 MB to
// 2.6 GB in 9 s, and a fresh client got 3 messages in 2 s instead of about 180. Buffers now grow
// with the bytes that came.
TEST(IgtlServer, AHeaderClaimingAHugeBodyCostsOnlyWhatArrives) {
  ServerOptions o;
  o.port = 0;
  auto server = Server::start(o);
  ASSERT_TRUE(server);
  const auto before = resident_bytes();
  boost::asio::io_context io;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::socket>> claimers;
  const Bytes claim = header_claiming(100u << 20);
  for (int k = 0; k < 20; ++k) {
    auto s = std::make_unique<boost::asio::ip::tcp::socket>(io);
    s->connect({boost::asio::ip::make_address("127.0.0.1"), (*server)->port()});
    boost::asio::write(*s, boost::asio::buffer(claim));
    boost::asio::write(*s, boost::asio::buffer(std::string(1000, 'x')));  // a trickle of the body
    claimers.push_back(std::move(s));
  }
  for (int k = 0; k < 500 && (*server)->clients().size() < 20; ++k) std::this_thread::sleep_for(2ms);
  std::this_thread::sleep_for(200ms);  // let the server act on the headers
  const auto grown = static_cast<double>(resident_bytes() - std::min(before, resident_bytes()));
  std::printf("resident memory grew by %.1f MB for 20 headers claiming 100 MB each\n", grown / 1e6);
  EXPECT_LT(grown, 64e6) << "the claimed bodies were allocated before their bytes came";
  // A well-behaved client beside them gets its messages at the rate they are sent.
  Inbox inbox;
  auto client = Client::connect("127.0.0.1", (*server)->port(), inbox.handler());
  ASSERT_TRUE(client);
  for (int k = 0; k < 500 && (*server)->clients().size() < 21; ++k) std::this_thread::sleep_for(2ms);
  for (int k = 0; k < 180; ++k) (*server)->broadcast(transform_message("StylusTipToReference", k));
  EXPECT_TRUE(inbox.wait([](const auto& ev) { return messages(ev) >= 180; }, 5s)) << messages(inbox.events);
}

TEST(IgtlServer, ClientsTogetherCannotHoldMoreThanTheReceiveBudget) {
  ServerOptions o;
  o.port = 0;
  o.max_receive_bytes = 1u << 20;
  Inbox events;
  auto server = Server::start(o, events.handler());
  ASSERT_TRUE(server);
  boost::asio::io_context io;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::socket>> senders;
  const Bytes claim = header_claiming(600u << 10);
  for (int k = 0; k < 2; ++k) {  // 2 x 600 KiB bodies, each nearly sent: more than the 1 MiB budget
    auto s = std::make_unique<boost::asio::ip::tcp::socket>(io);
    s->connect({boost::asio::ip::make_address("127.0.0.1"), (*server)->port()});
    boost::asio::write(*s, boost::asio::buffer(claim));
    boost::system::error_code ec;
    boost::asio::write(*s, boost::asio::buffer(std::string(590u << 10, 'x')), ec);
    senders.push_back(std::move(s));
  }
  ASSERT_TRUE(events.wait([](const auto& ev) {
    return std::any_of(ev.begin(), ev.end(), [](const auto& e) { return e.kind == ConnectionEvent::Kind::closed && e.reason.find("1 MiB") != std::string::npos; });
  })) << "the connection that would pass the budget is closed, saying why";
  // What the closed one held is given back: a good client still gets in and is heard.
  Inbox inbox;
  auto client = Client::connect("127.0.0.1", (*server)->port(), inbox.handler());
  ASSERT_TRUE(client);
  ASSERT_TRUE((*client)->send(transform_message("ReferenceToTracker", 1)));
  EXPECT_TRUE(events.wait([](const auto& ev) { return messages(ev) >= 1; }));
}

// 64 connections that never read once locked every new client out. The one stalled longest now
// makes room; a client that only listens and reads (3D Slicer) is never the one dropped.
TEST(IgtlServer, ANewClientMakesRoomByDroppingTheLongestStalled) {
  ServerOptions o;
  o.port = 0;
  o.max_clients = 4;
  o.send_buffer_bytes = 4096;
  o.queue_messages = 64;
  o.evict_stalled_after = 300ms;
  Inbox events;
  auto server = Server::start(o, events.handler());
  ASSERT_TRUE(server);
  Inbox listener_inbox;  // reads everything, sends nothing
  auto listener = Client::connect("127.0.0.1", (*server)->port(), listener_inbox.handler());
  ASSERT_TRUE(listener);
  boost::asio::io_context io;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::socket>> stalled;
  for (int k = 0; k < 3; ++k) {
    auto s = std::make_unique<boost::asio::ip::tcp::socket>(io);
    s->open(boost::asio::ip::tcp::v4());
    s->set_option(boost::asio::socket_base::receive_buffer_size(4096));
    s->connect({boost::asio::ip::make_address("127.0.0.1"), (*server)->port()});
    stalled.push_back(std::move(s));
  }
  for (int k = 0; k < 500 && (*server)->clients().size() < 4; ++k) std::this_thread::sleep_for(2ms);
  ASSERT_EQ((*server)->clients().size(), 4u);
  // Nobody stalled yet: a fifth client is refused.
  {
    Inbox none;
    auto early = Client::connect("127.0.0.1", (*server)->port(), none.handler());
    ASSERT_TRUE(early);
    ASSERT_TRUE(events.wait([](const auto& ev) {
      return std::any_of(ev.begin(), ev.end(), [](const auto& e) { return e.reason.find("refused a new client") != std::string::npos; });
    }));
  }
  // State at 100 Hz until the stalled ones' writes have been pending long enough.
  int k = 0;
  const auto all_stalled = [&] {
    int n = 0;
    for (const auto& c : (*server)->clients()) n += c.stalled >= 400ms ? 1 : 0;
    return n;
  };
  for (; k < 2000 && all_stalled() < 3; ++k) {
    for (int m = 0; m < 10; ++m) (*server)->broadcast(transform_message("StylusTipToReference", k));
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(all_stalled(), 3) << "the sockets that never read should have filled";
  Inbox newcomer_inbox;
  auto newcomer = Client::connect("127.0.0.1", (*server)->port(), newcomer_inbox.handler());
  ASSERT_TRUE(newcomer);
  ASSERT_TRUE(events.wait([](const auto& ev) {
    return std::any_of(ev.begin(), ev.end(), [](const auto& e) { return e.reason.find("dropped to make room") != std::string::npos; });
  })) << "a stalled client is dropped, and the log says which";
  // The newcomer and the listener both keep receiving.
  const std::size_t listener_before = [&] {
    std::lock_guard lock(listener_inbox.mutex);
    return messages(listener_inbox.events);
  }();
  for (int m = 0; m < 100; ++m) {
    (*server)->broadcast(transform_message("StylusTipToReference", k + m));
    std::this_thread::sleep_for(2ms);
  }
  EXPECT_TRUE(newcomer_inbox.wait([](const auto& ev) { return messages(ev) >= 100; })) << messages(newcomer_inbox.events);
  EXPECT_TRUE(listener_inbox.wait([&](const auto& ev) { return messages(ev) >= listener_before + 100; }));
  EXPECT_TRUE((*listener)->connected()) << "the client that reads was never dropped";
  EXPECT_EQ((*server)->clients().size(), 4u);
}

TEST(IgtlServer, AThousandMalformedMessagesEachCloseOnlyTheirConnection) {
  ServerOptions o;
  o.port = 0;
  o.limits.max_body_bytes = 1 << 20;
  Inbox events;
  auto server = Server::start(o, events.handler());
  ASSERT_TRUE(server);
  Inbox good_inbox;
  auto good = Client::connect("127.0.0.1", (*server)->port(), good_inbox.handler());
  ASSERT_TRUE(good);
  const Bytes valid = *transform_message("StylusTipToReference", 1);
  // Five kinds: bad CRC, oversized body, unknown type, truncated header and a body cut short (the
  // peer closes after those two).
  std::vector<Bytes> kinds;
  Bytes crc = valid;
  crc[70] ^= 0xFF;
  kinds.push_back(crc);
  Message big;
  big.header.type = "IMAGE";
  big.content.assign(16, 0);
  Bytes oversized = *encode_message(big);
  for (int i = 0; i < 8; ++i) oversized[42 + i] = 0xFF;  // body size field
  kinds.push_back(Bytes(oversized.begin(), oversized.begin() + kHeaderSize));
  Message odd;
  odd.header.type = "NOT_A_TYPE";
  kinds.push_back(*encode_message(odd));
  kinds.push_back(Bytes(valid.begin(), valid.begin() + 30));
  kinds.push_back(Bytes(valid.begin(), valid.begin() + kHeaderSize + 20));  // then the peer goes, mid-body
  const std::string expected[] = {"CRC", "exceeds the limit", "unknown message type", "truncated header", "mid-message"};
  boost::asio::io_context io;
  for (int k = 0; k < 1000; ++k) {
    boost::asio::ip::tcp::socket s(io);
    s.connect({boost::asio::ip::make_address("127.0.0.1"), (*server)->port()});
    boost::asio::write(s, boost::asio::buffer(kinds[static_cast<std::size_t>(k % 5)]));
    if (k % 5 >= 3) s.shutdown(boost::asio::ip::tcp::socket::shutdown_send);
    // The server closes its side: reading gives EOF (or a reset) soon.
    std::array<char, 16> sink;
    boost::system::error_code ec;
    s.read_some(boost::asio::buffer(sink), ec);
    EXPECT_TRUE(ec) << "connection " << k << " should have been closed by the server";
  }
  ASSERT_TRUE(events.wait([](const auto& ev) {
    return std::count_if(ev.begin(), ev.end(), [](const auto& e) { return e.kind == ConnectionEvent::Kind::closed; }) >= 1000;
  }));
  int matched[5] = {0, 0, 0, 0, 0};
  {
    std::lock_guard lock(events.mutex);
    for (const auto& e : events.events) {
      if (e.kind != ConnectionEvent::Kind::closed) continue;
      for (int i = 0; i < 5; ++i) matched[i] += e.reason.find(expected[i]) != std::string::npos ? 1 : 0;
    }
  }
  for (int i = 0; i < 5; ++i) EXPECT_EQ(matched[i], 200) << expected[i];
  // The well-behaved client was never disturbed and still receives.
  EXPECT_TRUE((*good)->connected());
  (*server)->broadcast(transform_message("StylusTipToReference", 2));
  EXPECT_TRUE(good_inbox.wait([](const auto& ev) { return messages(ev) >= 1; }));
}

TEST(IgtlServer, ClientSeesTheServerGoAndRefusedConnections) {
  ServerOptions o;
  o.port = 0;
  auto server = Server::start(o);
  ASSERT_TRUE(server);
  const auto port = (*server)->port();
  Inbox inbox;
  auto client = Client::connect("127.0.0.1", port, inbox.handler());
  ASSERT_TRUE(client);
  (*server)->stop();
  ASSERT_TRUE(inbox.wait([](const auto& ev) {
    return std::any_of(ev.begin(), ev.end(), [](const auto& e) { return e.kind == ConnectionEvent::Kind::closed; });
  }));
  EXPECT_FALSE((*client)->connected());
  EXPECT_FALSE((*client)->send(transform_message("X", 0)));
  const auto refused = Client::connect("127.0.0.1", port, {}, 2s);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::device);
}

TEST(IgtlServer, TheReferenceLibrarysClientReceivesOurTransforms) {
  ServerOptions o;
  o.port = 0;
  auto server = Server::start(o);
  ASSERT_TRUE(server);
  auto socket = ::igtl::ClientSocket::New();
  ASSERT_EQ(socket->ConnectToServer("127.0.0.1", (*server)->port()), 0);
  std::this_thread::sleep_for(100ms);  // let the server register it
  for (int k = 0; k < 10; ++k) (*server)->broadcast(transform_message("StylusTipToReference", k));
  for (int k = 0; k < 10; ++k) {
    auto header = ::igtl::MessageHeader::New();
    header->InitPack();
    ASSERT_EQ(socket->Receive(header->GetPackPointer(), header->GetPackSize()), header->GetPackSize());
    header->Unpack();
    EXPECT_STREQ(header->GetDeviceType(), "TRANSFORM");
    EXPECT_STREQ(header->GetDeviceName(), "StylusTipToReference");
    auto t = ::igtl::TransformMessage::New();
    t->SetMessageHeader(header);
    t->AllocatePack();
    ASSERT_EQ(socket->Receive(t->GetPackBodyPointer(), t->GetPackBodySize()), t->GetPackBodySize());
    ASSERT_TRUE(t->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY);
    ::igtl::Matrix4x4 m;
    t->GetMatrix(m);
    EXPECT_FLOAT_EQ(m[0][3], static_cast<float>(k));
  }
  socket->CloseSocket();
}

}  // namespace
}  // namespace ignav::streaming::igtl
