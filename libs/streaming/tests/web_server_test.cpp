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
#include <vector>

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

  /// A request as a program sends it (no Origin); POST says its body is JSON unless told otherwise.
  http::response<http::string_body> request(http::verb verb, const std::string& target, const std::string& body = {},
                                            const std::vector<std::pair<http::field, std::string>>& headers = {}) {
    asio::io_context io;
    beast::tcp_stream stream(io);
    stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "127.0.0.1");
    if (verb == http::verb::post) req.set(http::field::content_type, "application/json");
    for (const auto& [field, value] : headers) req.set(field, value);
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
  /// A browser's upgrade: with the Host and Origin headers given; ec says whether it was taken.
  WsClient(std::uint16_t port, const std::string& host, const std::string& origin, beast::error_code& ec) {
    beast::get_lowest_layer(ws).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) { req.set(http::field::origin, origin); }));
    ws.handshake(host, "/ws", ec);
  }
  std::string read() {
    beast::flat_buffer buffer;
    ws.read(buffer);
    return beast::buffers_to_string(buffer.data());
  }
};

// Any page the user opens can make the browser talk to loopback. The hostile-input sweep drove the
// navigator from http://evil.example and overwrote a plan with a text/plain POST; both are refused.
TEST_F(WebServerTest, RefusesForeignOriginsOnEveryKindOfRequest) {
  start({{"POST", "/api/plan", [](const Request&) { return Response::json("{\"saved\": true}"); }},
         {"GET", "/api/session", [](const Request&) { return Response::json("{}"); }}});
  const std::string own = "http://127.0.0.1:" + std::to_string(server_->port());
  for (const std::string& origin : std::vector<std::string>{"http://evil.example", "null", "http://127.0.0.1:1", "https://127.0.0.1:" + std::to_string(server_->port())}) {
    const auto get = request(http::verb::get, "/api/session", {}, {{http::field::origin, origin}});
    EXPECT_EQ(get.result_int(), 403u) << origin;
    EXPECT_NE(get.body().find("Origin"), std::string::npos) << get.body();
    EXPECT_EQ(request(http::verb::get, "/", {}, {{http::field::origin, origin}}).result_int(), 403u) << origin;
    EXPECT_EQ(request(http::verb::post, "/api/plan", "{}", {{http::field::origin, origin}}).result_int(), 403u) << origin;
    beast::error_code ec;
    WsClient ws(server_->port(), "127.0.0.1:" + std::to_string(server_->port()), origin, ec);
    EXPECT_TRUE(ec) << "the WebSocket upgrade from " << origin << " was taken";
  }
  EXPECT_EQ(server_->clients().size(), 0u);
  // The server's own pages, and programs that send no Origin, are served.
  EXPECT_EQ(request(http::verb::get, "/api/session", {}, {{http::field::origin, own}, {http::field::host, "127.0.0.1:" + std::to_string(server_->port())}})
                .result_int(),
            200u);
  EXPECT_EQ(request(http::verb::post, "/api/plan", "{}").result_int(), 200u);
  beast::error_code ec;
  WsClient page(server_->port(), "127.0.0.1:" + std::to_string(server_->port()), own, ec);
  EXPECT_FALSE(ec) << ec.message();
  EXPECT_TRUE(wait_for([](const auto& ev) {
    return std::any_of(ev.begin(), ev.end(), [](const WebEvent& e) { return e.kind == WebEvent::Kind::http_error && e.text.find("evil.example") != std::string::npos; });
  })) << "refusals are reported to the app";
}

// DNS rebinding: evil.example made to resolve to 127.0.0.1 gives the page the same origin as the
// server's, so only the Host header tells.
TEST_F(WebServerTest, RefusesAForeignHostNameAndServesListedOnes) {
  WebServerOptions options;
  options.allowed_hosts = {"Navigator.Lab"};
  options.allowed_origins = {"http://planner.lab:8080"};
  start({{"GET", "/api/session", [](const Request&) { return Response::json("{}"); }}}, options);
  const std::string port = std::to_string(server_->port());
  const auto rebound = request(http::verb::get, "/api/session", {}, {{http::field::host, "evil.example:" + port}, {http::field::origin, "http://evil.example:" + port}});
  EXPECT_EQ(rebound.result_int(), 403u);
  EXPECT_NE(rebound.body().find("Host 'evil.example:" + port + "'"), std::string::npos) << rebound.body();
  EXPECT_EQ(request(http::verb::get, "/", {}, {{http::field::host, "evil.example"}}).result_int(), 403u);
  beast::error_code ec;
  WsClient ws(server_->port(), "evil.example:" + port, "http://evil.example:" + port, ec);
  EXPECT_TRUE(ec);
  for (const std::string& host : std::vector<std::string>{"localhost:" + port, "LOCALHOST", "[::1]:" + port, "192.168.7.9:" + port, "navigator.lab:" + port})
    EXPECT_EQ(request(http::verb::get, "/api/session", {}, {{http::field::host, host}}).result_int(), 200u) << host;
  EXPECT_EQ(request(http::verb::get, "/api/session", {}, {{http::field::host, "127.0.0.1:" + port}, {http::field::origin, "http://planner.lab:8080"}}).result_int(),
            200u)
      << "a listed origin";
}

TEST_F(WebServerTest, AStateChangingRequestMustSayItIsJson) {
  int saved = 0;
  start({{"POST", "/api/plan", [&saved](const Request&) {
            ++saved;
            return Response::json("{}");
          }}});
  for (const std::string& type : std::vector<std::string>{"text/plain", "text/plain;charset=UTF-8", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x",
                                 "application/jsonp", ""}) {
    const auto res = request(http::verb::post, "/api/plan", "{}", {{http::field::content_type, type}});
    EXPECT_EQ(res.result_int(), 415u) << "'" << type << "'";
    EXPECT_NE(res.body().find("application/json"), std::string::npos) << res.body();
  }
  EXPECT_EQ(saved, 0);
  EXPECT_EQ(request(http::verb::post, "/api/plan", "{}", {{http::field::content_type, "Application/JSON; charset=utf-8"}}).result_int(), 200u);
  EXPECT_EQ(saved, 1);
}

TEST_F(WebServerTest, AHandlerThatThrowsAnswers500AndTheServerGoesOn) {
  start({{"GET", "/api/bug", [](const Request&) -> Response { throw std::runtime_error("a bug"); }},
         {"GET", "/api/ok", [](const Request&) { return Response::json("{}"); }}});
  const auto bug = request(http::verb::get, "/api/bug");
  EXPECT_EQ(bug.result_int(), 500u);
  EXPECT_NE(bug.body().find("a bug"), std::string::npos);
  EXPECT_EQ(request(http::verb::get, "/api/ok").result_int(), 200u);
}

TEST(RefuseRequest, JudgesTheHeadersAlone) {
  WebServerOptions options;
  EXPECT_FALSE(refuse_request(options, {"GET", std::string("127.0.0.1:8090"), std::nullopt, ""}));
  EXPECT_FALSE(refuse_request(options, {"GET", std::nullopt, std::nullopt, ""})) << "HTTP/1.0 without a Host: not a browser";
  EXPECT_FALSE(refuse_request(options, {"GET", std::string("127.0.0.1:8090"), std::string("HTTP://127.0.0.1:8090"), ""}));
  const auto no_host = refuse_request(options, {"GET", std::nullopt, std::string("http://127.0.0.1:8090"), ""});
  ASSERT_TRUE(no_host);
  EXPECT_EQ(no_host->status, 403u);
  const auto control = refuse_request(options, {"GET", std::string("evil\x01\n.example"), std::nullopt, ""});
  ASSERT_TRUE(control);
  EXPECT_EQ(control->reason.find('\n'), std::string::npos) << "a header's value is printed safely";
  EXPECT_FALSE(refuse_request(options, {"PUT", std::string("127.0.0.1"), std::nullopt, " application/json "}));
}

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
