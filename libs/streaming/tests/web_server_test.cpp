// SPDX-License-Identifier: BSD-3-Clause
// The viewer's server, spoken to over loopback by Beast clients: static files (and what it must
// refuse), routes, WebSocket broadcast and commands, and a page that stops reading.
#include "ignav/streaming/web_server.hpp"

#include <atomic>
#include <chrono>
#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <gtest/gtest.h>

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using namespace ignav::streaming::web;
using namespace std::chrono_literals;

class WebServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() / ("ignav_web_" + std::to_string(::getpid()) + "_" +
                                                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_ / "assets");
    std::ofstream(root_ / "index.html") << "<!doctype html><title>ignav</title>";
    std::ofstream(root_ / "assets" / "app.js") << "console.log('hi');";
    std::ofstream(root_.parent_path() / (root_.filename().string() + "_secret.txt")) << "the-sibling-file-content";
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(root_);
    std::filesystem::remove(root_.parent_path() / (root_.filename().string() + "_secret.txt"));
  }

  void start(std::vector<Route> routes = {}, WebServerOptions options = {}) {
    options.port = 0;
    options.static_root = root_;
    auto s = WebServer::start(options, std::move(routes), [this](const WebEvent& e) {
      std::lock_guard lock(mutex_);
      events_.push_back(e);
      cv_.notify_all();
    });
    ASSERT_TRUE(s.has_value()) << s.error().message;
    server_ = std::move(*s);
  }

  http::response<http::string_body> request(http::verb verb, const std::string& target, const std::string& body = {}) {
    asio::io_context io;
    beast::tcp_stream stream(io);
    stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "127.0.0.1");
    req.body() = body;
    req.prepare_payload();
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(stream, buffer, res);
    return res;
  }

  bool wait_for(const std::function<bool(const std::vector<WebEvent>&)>& done, std::chrono::milliseconds timeout = 3s) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return done(events_); });
  }

  std::filesystem::path root_;
  std::unique_ptr<WebServer> server_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<WebEvent> events_;
};

TEST_F(WebServerTest, ServesTheFolderWithContentTypesAndIndexAtTheRoot) {
  start();
  auto index = request(http::verb::get, "/");
  EXPECT_EQ(index.result_int(), 200u);
  EXPECT_EQ(index.body(), "<!doctype html><title>ignav</title>");
  EXPECT_EQ(index[http::field::content_type], "text/html; charset=utf-8");
  auto js = request(http::verb::get, "/assets/app.js?v=3");
  EXPECT_EQ(js.result_int(), 200u);
  EXPECT_EQ(js[http::field::content_type], "text/javascript; charset=utf-8");
  EXPECT_EQ(request(http::verb::get, "/missing.js").result_int(), 404u);
}

TEST_F(WebServerTest, RefusesPathsThatLeaveTheFolder) {
  start();
  const std::string sibling = "/../" + root_.filename().string() + "_secret.txt";
  for (const std::string& target : {sibling, std::string("/assets/../../x"), std::string("/a\\b")}) {
    auto res = request(http::verb::get, target);
    EXPECT_EQ(res.result_int(), 400u) << target;
    EXPECT_EQ(res.body().find("the-sibling-file-content"), std::string::npos);
  }
  // A link inside the folder that points out of it is refused too.
  std::filesystem::create_symlink(root_.parent_path() / (root_.filename().string() + "_secret.txt"), root_ / "link.txt");
  EXPECT_EQ(request(http::verb::get, "/link.txt").result_int(), 400u);
}

TEST_F(WebServerTest, RoutesGetTheMethodBodyAndQuery) {
  start({{"POST", "/api/echo", [](const Request& r) { return Response::json("{\"body\": \"" + r.body + "\", \"query\": \"" + r.query + "\"}"); }},
         {"GET", "/api/fail", [](const Request&) { return Response::error(422, "no \"plan\" yet"); }}});
  auto echo = request(http::verb::post, "/api/echo?x=1", "abc");
  EXPECT_EQ(echo.result_int(), 200u);
  EXPECT_EQ(echo.body(), R"({"body": "abc", "query": "x=1"})");
  EXPECT_EQ(echo[http::field::content_type], "application/json");
  auto failed = request(http::verb::get, "/api/fail");
  EXPECT_EQ(failed.result_int(), 422u);
  EXPECT_EQ(failed.body(), R"({"error": "no \"plan\" yet"})");
  EXPECT_EQ(request(http::verb::get, "/api/echo").result_int(), 405u);
  EXPECT_EQ(request(http::verb::post, "/api/none").result_int(), 404u);
}

TEST_F(WebServerTest, RefusesABodyOverTheLimit) {
  WebServerOptions options;
  options.max_request_body_bytes = 1000;
  start({{"POST", "/api/echo", [](const Request& r) { return Response::json(std::to_string(r.body.size())); }}}, options);
  EXPECT_EQ(request(http::verb::post, "/api/echo", std::string(999, 'x')).body(), "999");
  EXPECT_EQ(request(http::verb::post, "/api/echo", std::string(5000, 'x')).result_int(), 400u);
  EXPECT_TRUE(wait_for([](const auto& ev) { return !ev.empty() && ev.back().kind == WebEvent::Kind::http_error; }));
}

struct WsClient {
  asio::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  explicit WsClient(std::uint16_t port) {
    beast::get_lowest_layer(ws).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.handshake("127.0.0.1", "/ws");
  }
  std::string read() {
    beast::flat_buffer buffer;
    ws.read(buffer);
    return beast::buffers_to_string(buffer.data());
  }
};

TEST_F(WebServerTest, BroadcastsToEveryPageAndHearsCommands) {
  start();
  WsClient a(server_->port());
  WsClient b(server_->port());
  ASSERT_TRUE(wait_for([](const auto& ev) { return ev.size() == 2; }));
  EXPECT_EQ(server_->clients().size(), 2u);
  server_->broadcast(std::make_shared<const std::string>(R"({"type":"state","seq":1})"));
  EXPECT_EQ(a.read(), R"({"type":"state","seq":1})");
  EXPECT_EQ(b.read(), R"({"type":"state","seq":1})");
  a.ws.write(asio::buffer(std::string(R"({"command":"capture"})")));
  ASSERT_TRUE(wait_for([](const auto& ev) { return ev.size() == 3; }));
  std::uint64_t from = 0;
  {
    std::lock_guard lock(mutex_);
    EXPECT_EQ(events_[2].kind, WebEvent::Kind::message);
    EXPECT_EQ(events_[2].text, R"({"command":"capture"})");
    from = events_[2].client;
  }
  server_->send(from, std::make_shared<const std::string>("only a"));
  EXPECT_EQ(a.read(), "only a");
  a.ws.close(websocket::close_code::normal);
  ASSERT_TRUE(wait_for([](const auto& ev) { return ev.back().kind == WebEvent::Kind::closed; }));
  EXPECT_EQ(server_->clients().size(), 1u);
}

TEST_F(WebServerTest, RefusesAWebSocketElsewhere) {
  start();
  asio::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  beast::get_lowest_layer(ws).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
  beast::error_code ec;
  ws.handshake("127.0.0.1", "/elsewhere", ec);
  EXPECT_TRUE(ec);
}

TEST_F(WebServerTest, APageThatStopsReadingLosesOldStateNotTheOthers) {
  WebServerOptions options;
  options.queue_messages = 4;
  start({}, options);
  WsClient stalled(server_->port());
  beast::get_lowest_layer(stalled.ws).socket().set_option(asio::socket_base::receive_buffer_size(4096));
  WsClient live(server_->port());
  ASSERT_TRUE(wait_for([](const auto& ev) { return ev.size() == 2; }));
  const std::string payload(2000, 'x');
  const int total = 3000;
  int last_seen = -1;
  // The newest message always reaches a page that reads (only the oldest are dropped), so the
  // live page's reader ends at the last one, however loaded the machine.
  std::thread reader([&] {
    while (last_seen != total - 1) {
      const std::string m = live.read();
      last_seen = std::stoi(m.substr(0, 6));
    }
  });
  const auto start_time = std::chrono::steady_clock::now();
  for (int i = 0; i < total; ++i) {
    char seq[8];
    std::snprintf(seq, sizeof seq, "%06d", i);
    server_->broadcast(std::make_shared<const std::string>(seq + payload));
    std::this_thread::sleep_for(50us);
  }
  const auto elapsed = std::chrono::steady_clock::now() - start_time;
  reader.join();
  EXPECT_EQ(last_seen, total - 1) << "the live page gets the newest message";
  EXPECT_LT(elapsed, 10s) << "broadcasting never waits for the stalled page";
  auto stats = server_->clients();
  ASSERT_EQ(stats.size(), 2u);
  std::sort(stats.begin(), stats.end(), [](const auto& a, const auto& b) { return a.client < b.client; });  // the stalled page came first
  EXPECT_GT(stats[0].dropped, 1000u) << "the stalled page's queue drops its oldest";
  EXPECT_LT(stats[1].dropped, stats[0].dropped) << "the live page keeps far more";
}

// A reply to a page's command (an error, say) is not pushed out of its queue by the state that
// keeps coming while the page is behind: it arrives when the page reads again.
TEST_F(WebServerTest, APageThatFallsBehindStillGetsItsReplies) {
  WebServerOptions options;
  options.queue_messages = 4;
  start({}, options);
  WsClient slow(server_->port());
  beast::get_lowest_layer(slow.ws).socket().set_option(asio::socket_base::receive_buffer_size(4096));
  ASSERT_TRUE(wait_for([](const auto& ev) { return ev.size() == 1; }));
  std::uint64_t id = 0;
  {
    std::lock_guard lock(mutex_);
    id = events_.front().client;
  }
  const std::string payload(4000, 'x');
  const auto flood = [&](int n) {
    for (int i = 0; i < n; ++i) server_->broadcast(std::make_shared<const std::string>("state" + payload));
  };
  flood(1500);  // far more than the sockets' buffers and the queue hold
  server_->send(id, std::make_shared<const std::string>("reply: registration needs 3 or more"));
  flood(1500);
  server_->broadcast(std::make_shared<const std::string>("last"));
  std::this_thread::sleep_for(200ms);  // let the I/O thread queue them all before the page reads
  bool replied = false;
  for (std::string m; m != "last";) {
    m = slow.read();
    replied = replied || m.rfind("reply:", 0) == 0;
  }
  EXPECT_TRUE(replied) << "the reply was dropped with the old state";
  const auto stats = server_->clients();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_GT(stats[0].dropped, 1000u) << "the page did fall behind: its old state was dropped";
}

}  // namespace
