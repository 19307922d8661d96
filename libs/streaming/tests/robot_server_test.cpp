// SPDX-License-Identifier: BSD-3-Clause
// The needle robot's server: active-client control, commands answered by id, the status and the
// holder's pose streamed, malformed commands refused, and a dropped active client stopping the robot.
#include "ignav/streaming/robot_server.hpp"

#include <atomic>
#include <thread>

#include <condition_variable>
#include <map>
#include <mutex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ignav/sim/simulated_needle_robot.hpp"
#include "ignav/streaming/robot_client.hpp"

namespace ignav::streaming::igtl {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

/// A raw client, which can send what the library's RobotClient never would (malformed content),
/// and waits for the RTS_COMMAND with the same id.
class RawClient {
 public:
  explicit RawClient(std::uint16_t port) {
    auto c = Client::connect("127.0.0.1", port, [this](const ConnectionEvent& e) { on_event(e); });
    if (!c) throw std::runtime_error(c.error().message);
    client_ = std::move(*c);
  }
  json command(const std::string& name, const std::string& content = "{}") {
    const std::uint32_t id = next_id_++;
    Message m;
    m.header.type = "COMMAND";
    m.header.device_name = "Client";
    m.content = *encode_command({id, name, 3, content});
    client_->send(std::make_shared<const Bytes>(*encode_message(m)));
    std::unique_lock lock(mutex_);
    if (!seen_.wait_for(lock, 3s, [&] { return replies_.contains(id); })) return json{{"timeout", true}};
    return replies_[id];
  }
  [[nodiscard]] std::size_t transforms() const {
    std::lock_guard lock(mutex_);
    return transforms_;
  }
  [[nodiscard]] std::size_t statuses() const {
    std::lock_guard lock(mutex_);
    return statuses_;
  }
  void close() { client_->close(); }

 private:
  void on_event(const ConnectionEvent& e) {
    if (e.kind != ConnectionEvent::Kind::message) return;
    std::lock_guard lock(mutex_);
    const auto& type = e.message.header.type;
    if (type == "TRANSFORM" && e.message.header.device_name == "NeedleHolderToRobot") ++transforms_;
    if (type == "STATUS") ++statuses_;
    if (type != "RTS_COMMAND") return;
    const auto c = decode_command(e.message.content);
    if (!c) return;
    replies_[c->id] = json::parse(c->content);
    seen_.notify_all();
  }
  std::unique_ptr<Client> client_;
  mutable std::mutex mutex_;
  std::condition_variable seen_;
  std::map<std::uint32_t, json> replies_;
  std::size_t transforms_ = 0, statuses_ = 0;
  std::uint32_t next_id_ = 1;
};

struct Running {
  sim::SimulatedNeedleRobot robot;
  std::unique_ptr<RobotServer> server;
  Running() {
    EXPECT_TRUE(robot.connect());
    EXPECT_TRUE(robot.enable());
    RobotServerOptions o;
    o.server.port = 0;
    auto s = RobotServer::start(robot, o);
    if (!s) throw std::runtime_error(s.error().message);
    server = std::move(*s);
  }
};

TEST(RobotServer, OneClientAtATimeMovesTheRobotAndEveryoneSeesIt) {
  Running r;
  RawClient a(r.server->port()), b(r.server->port());
  EXPECT_EQ(b.command("MoveJoints", R"({"joints": [1, 0, 1, 0]})")["ok"], false) << "no control yet";
  EXPECT_EQ(a.command("RequestControl")["ok"], true);
  const auto refused = b.command("RequestControl");
  EXPECT_EQ(refused["ok"], false);
  EXPECT_NE(refused["error"].get<std::string>().find("has control"), std::string::npos) << refused.dump();
  EXPECT_EQ(b.command("MoveJoints", R"({"joints": [1, 0, 1, 0]})")["ok"], false);
  EXPECT_EQ(a.command("MoveJoints", R"({"joints": [2, 1, 2, 1]})")["ok"], true);
  const auto beyond = a.command("MoveJoints", R"({"joints": [0, 0, 30, 0]})");
  EXPECT_EQ(beyond["ok"], false);
  EXPECT_NE(beyond["error"].get<std::string>().find("x2"), std::string::npos) << beyond.dump();
  const auto path = a.command("AlignToPath", R"({"entry_mm": [3, 2, 40], "target_mm": [1, 1, -60]})");
  EXPECT_EQ(path["ok"], true) << path.dump();
  EXPECT_EQ(path["joints_mm"].size(), 4u);
  const auto status = b.command("GetStatus");
  EXPECT_EQ(status["ok"], true);
  EXPECT_EQ(status["in_control"], false);
  EXPECT_EQ(status["status"]["state"], "moving");
  std::this_thread::sleep_for(300ms);
  EXPECT_GT(b.transforms(), 5u) << "NeedleHolderToRobot at 50 Hz";
  EXPECT_GT(b.statuses(), 5u);
  EXPECT_EQ(b.command("Stop")["ok"], true) << "anyone may stop it";
  EXPECT_EQ(a.command("ReleaseControl")["ok"], true);
  EXPECT_EQ(b.command("RequestControl")["ok"], true);
}

TEST(RobotServer, MalformedCommandsAreRefusedAndNothingMoves) {
  Running r;
  RawClient a(r.server->port());
  ASSERT_EQ(a.command("RequestControl")["ok"], true);
  for (const auto& [name, content] : std::vector<std::pair<std::string, std::string>>{{"MoveJoints", "not json"},
                                                                                     {"MoveJoints", R"({"joints": [1, 2, 3]})"},
                                                                                     {"MoveJoints", R"({"joints": [1, "x", 3, 4]})"},
                                                                                     {"AlignToPath", R"({"entry_mm": [0, 0, 10]})"},
                                                                                     {"AlignToPath", R"({"entry_mm": [0, 0, 10], "target_mm": [0, 0, 10]})"},
                                                                                     {"Teleport", "{}"},
                                                                                     {"MoveJoints", "[1, 2, 3, 4]"}}) {
    const auto reply = a.command(name, content);
    EXPECT_EQ(reply["ok"], false) << name << " " << content;
    EXPECT_FALSE(reply["error"].get<std::string>().empty());
  }
  EXPECT_EQ(r.robot.status().state, robot::RobotState::enabled);
  EXPECT_EQ(r.robot.status().joints, (robot::Joints{0, 0, 0, 0}));
}

TEST(RobotServer, TheActiveClientDroppingStopsTheRobotAndFreesControl) {
  Running r;
  RawClient watcher(r.server->port());
  {
    RawClient a(r.server->port());
    ASSERT_EQ(a.command("RequestControl")["ok"], true);
    ASSERT_EQ(a.command("MoveJoints", R"({"joints": [15, 0, 15, 0]})")["ok"], true);
    std::this_thread::sleep_for(200ms);
    a.close();
  }
  for (int k = 0; k < 100 && r.server->active_client(); ++k) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(r.server->active_client());
  const auto s = r.robot.status();
  EXPECT_EQ(s.state, robot::RobotState::enabled) << "stopped, not moving";
  EXPECT_LT(s.joints[0], 15.0) << "it stopped where it was";
  EXPECT_EQ(watcher.command("RequestControl")["ok"], true);
}

TEST(RobotClient, AlignsWaitsUntilReachedAndSeesTheHolderStreamed) {
  Running r;
  auto c = RobotClient::connect("127.0.0.1", r.server->port());
  ASSERT_TRUE(c) << c.error().message;
  auto& client = **c;
  ASSERT_TRUE(client.request_control());
  const Eigen::Vector3d entry(4, -3, 150), target(1, 2, -40);
  auto a = client.align_to_path(entry, target);
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_LT(a->residual_offset_mm, 1e-9);
  EXPECT_LT(a->residual_angle_deg, 1e-9);
  std::size_t polls = 0;
  auto reached = client.wait_until_reached(a->joints, 0.01, 10s, [&](const RemoteRobotStatus&) { ++polls; });
  ASSERT_TRUE(reached) << reached.error().message;
  EXPECT_GT(polls, 2u) << "it was followed while it moved";
  EXPECT_TRUE(reached->in_control);
  EXPECT_EQ(reached->state, robot::RobotState::enabled);
  std::this_thread::sleep_for(100ms);
  const auto pose = client.holder_pose();
  ASSERT_TRUE(pose);
  EXPECT_LT((pose->matrix() - robot::holder_pose(r.robot.geometry(), a->joints).matrix()).norm(), 0.05) << "float32 on the wire, and joints within 0.01 mm";
  // The axis it reached holds the path: the target lies on it.
  const Eigen::Vector3d u = pose->linear().col(2);
  const Eigen::Vector3d rel = target - pose->translation();
  EXPECT_LT((rel - rel.dot(u) * u).norm(), 0.02);
}

TEST(RobotClient, RefusalsCarryTheServersReason) {
  Running r;
  auto c = RobotClient::connect("127.0.0.1", r.server->port());
  ASSERT_TRUE(c);
  const auto no_control = (*c)->move_joints({1, 1, 1, 1});
  ASSERT_FALSE(no_control);
  EXPECT_EQ(no_control.error().code, Errc::device);
  EXPECT_NE(no_control.error().message.find("RequestControl"), std::string::npos) << no_control.error().message;
  ASSERT_TRUE((*c)->request_control());
  const auto far = (*c)->align_to_path({60, 0, 100}, {0, 0, -50});
  ASSERT_FALSE(far);
  EXPECT_NE(far.error().message.find("beyond"), std::string::npos) << far.error().message;
  EXPECT_EQ(r.robot.status().state, robot::RobotState::enabled) << "a refused path moves nothing";
}

TEST(RobotClient, TwoClientsRacingForControlGetItOneAtATime) {
  Running r;
  constexpr int kClients = 8;
  std::vector<std::unique_ptr<RobotClient>> clients;
  for (int k = 0; k < kClients; ++k) {
    auto c = RobotClient::connect("127.0.0.1", r.server->port());
    ASSERT_TRUE(c);
    clients.push_back(std::move(*c));
  }
  for (int round = 0; round < 5; ++round) {
    std::atomic<int> granted{0}, refused{0}, winner{-1};
    std::vector<std::thread> racers;
    for (int k = 0; k < kClients; ++k)
      racers.emplace_back([&, k] {
        if (clients[k]->request_control()) {
          ++granted;
          winner = k;
        } else {
          ++refused;
        }
      });
    for (auto& t : racers) t.join();
    ASSERT_EQ(granted, 1) << "round " << round;
    EXPECT_EQ(refused, kClients - 1);
    for (int k = 0; k < kClients; ++k) {
      const auto moved = clients[k]->move_joints({0.5, 0, 0.5, 0});
      EXPECT_EQ(static_cast<bool>(moved), k == winner) << "client " << k;
    }
    ASSERT_TRUE(clients[winner]->stop());
    ASSERT_TRUE(clients[winner]->release_control());
  }
}

TEST(RobotClient, AStopFromAnotherClientEndsTheWaitWithWhereItStopped) {
  Running r;
  auto a = RobotClient::connect("127.0.0.1", r.server->port());
  auto b = RobotClient::connect("127.0.0.1", r.server->port());
  ASSERT_TRUE(a && b);
  ASSERT_TRUE((*a)->request_control());
  ASSERT_TRUE((*a)->move_joints({15, 0, 15, 0}));
  std::thread stopper([&] {
    std::this_thread::sleep_for(300ms);
    EXPECT_TRUE((*b)->stop());
  });
  const auto waited = (*a)->wait_until_reached({15, 0, 15, 0}, 0.01, 10s);
  stopper.join();
  ASSERT_FALSE(waited);
  EXPECT_EQ(waited.error().code, Errc::device);
  EXPECT_NE(waited.error().message.find("stopped at"), std::string::npos) << waited.error().message;
}

TEST(RobotClient, AServerThatGoesAwayIsAnErrorNotAHang) {
  auto r = std::make_unique<Running>();
  auto c = RobotClient::connect("127.0.0.1", r->server->port());
  ASSERT_TRUE(c);
  r.reset();
  for (int k = 0; k < 100 && (*c)->connected(); ++k) std::this_thread::sleep_for(10ms);
  const auto s = (*c)->status();
  ASSERT_FALSE(s);
  EXPECT_TRUE(s.error().code == Errc::device || s.error().code == Errc::timeout) << s.error().message;
  const auto refused = RobotClient::connect("127.0.0.1", 1, 500ms);
  EXPECT_FALSE(refused);
}

}  // namespace
}  // namespace ignav::streaming::igtl
