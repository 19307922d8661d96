// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/robot_server.hpp"

#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ignav/streaming/tracking_messages.hpp"

namespace ignav::streaming::igtl {

using nlohmann::json;

namespace {

Result<Eigen::Vector3d> xyz(const json& doc, const char* key) {
  if (!doc.contains(key) || !doc[key].is_array() || doc[key].size() != 3)
    return fail(Errc::invalid_argument, fmt::format("\"{}\" must be [x, y, z] in mm", key));
  Eigen::Vector3d p;
  for (int a = 0; a < 3; ++a) {
    const auto& v = doc[key][static_cast<std::size_t>(a)];
    if (!v.is_number() || !std::isfinite(v.get<double>())) return fail(Errc::invalid_argument, fmt::format("\"{}\" must hold three finite numbers", key));
    p[a] = v.get<double>();
  }
  return p;
}

json status_json(const robot::RobotStatus& s) {
  return {{"state", std::string(robot::to_string(s.state))}, {"joints_mm", s.joints}, {"target_mm", s.target}, {"fault", s.fault}};
}

std::uint16_t status_code(robot::RobotState s) {
  switch (s) {
    case robot::RobotState::enabled:
    case robot::RobotState::moving: return Status::ok;
    case robot::RobotState::connected: return Status::disabled;
    case robot::RobotState::disconnected: return Status::not_ready;
    case robot::RobotState::fault: return Status::hardware_failure;
  }
  return Status::unknown_error;
}

}  // namespace

struct RobotServer::Impl {
  robot::NeedleRobot& robot;
  RobotServerOptions options;
  EventHandler on_event;
  std::unique_ptr<Server> server;
  std::atomic<Server*> live{nullptr};  ///< the server, once it runs: the handler may be called before start returns
  mutable std::mutex mutex;
  std::optional<std::uint64_t> active;
  std::atomic<bool> stopping{false};
  std::thread status_thread;

  explicit Impl(robot::NeedleRobot& r) : robot(r) {}

  void reply(std::uint64_t client, const Command& asked, json content) {
    Message m;
    m.header.type = "RTS_COMMAND";
    m.header.device_name = "Robot";
    auto body = encode_command({asked.id, asked.name, 3, content.dump(-1, ' ', false, json::error_handler_t::replace)});
    if (!body) return;
    m.content = std::move(*body);
    Server* s = live.load();
    if (!s) return;
    if (auto bytes = encode_message(m)) s->send(client, std::make_shared<const Bytes>(std::move(*bytes)));
  }

  /// The command's answer; under the mutex.
  json answer(std::uint64_t client, const Command& c, const json& args) {
    const auto refuse = [](std::string why) { return json{{"ok", false}, {"error", std::move(why)}}; };
    const auto done = [](const Result<void>& r) { return r ? json{{"ok", true}, {"error", ""}} : json{{"ok", false}, {"error", r.error().message}}; };
    const bool in_control = active && *active == client;
    if (c.name == "GetStatus") {
      json out{{"ok", true}, {"error", ""}, {"status", status_json(robot.status())}, {"in_control", in_control}};
      return out;
    }
    if (c.name == "Stop") return done(robot.stop());
    if (c.name == "RequestControl") {
      if (active && *active != client) return refuse(fmt::format("client {} has control; it must release it (or disconnect) first", *active));
      active = client;
      return {{"ok", true}, {"error", ""}};
    }
    if (c.name == "ReleaseControl") {
      if (!in_control) return refuse("this client does not have control");
      active.reset();
      return {{"ok", true}, {"error", ""}};
    }
    if (c.name != "MoveJoints" && c.name != "AlignToPath")
      return refuse(fmt::format("unknown command '{}': RequestControl, ReleaseControl, MoveJoints, AlignToPath, Stop or GetStatus", c.name));
    if (!in_control) return refuse(fmt::format("{} needs control: send RequestControl first", c.name));
    if (c.name == "MoveJoints") {
      if (!args.contains("joints") || !args["joints"].is_array() || args["joints"].size() != 4)
        return refuse("\"joints\" must be [x1, y1, x2, y2] in mm");
      robot::Joints q{};
      for (std::size_t j = 0; j < 4; ++j) {
        const auto& v = args["joints"][j];
        if (!v.is_number() || !std::isfinite(v.get<double>())) return refuse("\"joints\" must hold four finite numbers");
        q[j] = v.get<double>();
      }
      return done(robot.move_to(q));
    }
    auto entry = xyz(args, "entry_mm");
    if (!entry) return refuse(entry.error().message);
    auto target = xyz(args, "target_mm");
    if (!target) return refuse(target.error().message);
    auto a = robot::align_to_path(robot.geometry(), *entry, *target);
    if (!a) return refuse(a.error().message);
    if (!a->reachable) {
      json out = refuse(a->reason);
      out["nearest_joints_mm"] = a->joints;
      out["residual_angle_deg"] = a->residual_angle_rad * 180 / 3.14159265358979323846;
      out["residual_offset_mm"] = a->residual_offset_mm;
      return out;
    }
    json out = done(robot.move_to(a->joints));
    out["joints_mm"] = a->joints;
    out["residual_angle_deg"] = a->residual_angle_rad * 180 / 3.14159265358979323846;
    out["residual_offset_mm"] = a->residual_offset_mm;
    return out;
  }

  void on_message(const ConnectionEvent& e) {
    if (e.message.header.type != "COMMAND") return;  // the robot listens to commands only
    auto c = decode_command(e.message.content);
    if (!c) return;  // nothing to answer to: the id is unknown
    const auto args = json::parse(c->content.empty() ? std::string("{}") : c->content, nullptr, false);
    json content;
    if (args.is_discarded() || !args.is_object()) {
      content = {{"ok", false}, {"error", fmt::format("the content of {} must be a JSON object", c->name)}};
    } else {
      std::lock_guard lock(mutex);
      content = answer(e.client, *c, args);
    }
    reply(e.client, *c, std::move(content));
  }

  void on_closed(const ConnectionEvent& e) {
    std::lock_guard lock(mutex);
    if (!active || *active != e.client) return;
    active.reset();
    (void)robot.stop();  // the active client is gone: a safe state, and control is free again
  }

  void broadcast_status() {
    while (!stopping) {
      const auto s = robot.status();
      Message m;
      m.header.type = "STATUS";
      m.header.device_name = "Robot";
      auto body = encode_status({status_code(s.state), 0, std::string(robot::to_string(s.state)).substr(0, 19), status_json(s).dump()});
      if (body) {
        m.content = std::move(*body);
        if (auto bytes = encode_message(m)) server->broadcast(std::make_shared<const Bytes>(std::move(*bytes)));
      }
      const TrackingFrame frame{s.stamp, FrameId{"Robot"}, {{FrameId{"NeedleHolder"}, s.T_robot_holder, ToolStatus::ok, 0}}};
      const double wall = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
      if (auto messages = tracking_messages(frame, {.header_version = 2, .wall_time_s = wall}))
        for (auto& b : *messages) server->broadcast(std::make_shared<const Bytes>(std::move(b)));
      std::this_thread::sleep_for(options.status_period);
    }
  }
};

RobotServer::RobotServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotServer::~RobotServer() { stop(); }

Result<std::unique_ptr<RobotServer>> RobotServer::start(robot::NeedleRobot& robot, const RobotServerOptions& options, EventHandler on_event) {
  if (options.status_period.count() <= 0) return fail(Errc::invalid_argument, "the status period must be positive");
  auto impl = std::make_unique<Impl>(robot);
  impl->options = options;
  impl->on_event = std::move(on_event);
  Impl* raw = impl.get();
  auto server = Server::start(options.server, [raw](const ConnectionEvent& e) {
    if (raw->on_event) raw->on_event(e);
    if (e.kind == ConnectionEvent::Kind::message) raw->on_message(e);
    if (e.kind == ConnectionEvent::Kind::closed) raw->on_closed(e);
  });
  if (!server) return std::unexpected(server.error());
  impl->server = std::move(*server);
  impl->live = impl->server.get();
  impl->status_thread = std::thread([raw] { raw->broadcast_status(); });
  return std::unique_ptr<RobotServer>(new RobotServer(std::move(impl)));
}

std::uint16_t RobotServer::port() const { return impl_->server->port(); }

std::optional<std::uint64_t> RobotServer::active_client() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->active;
}

void RobotServer::stop() {
  if (!impl_ || impl_->stopping.exchange(true)) return;
  if (impl_->status_thread.joinable()) impl_->status_thread.join();
  impl_->server->stop();
  std::lock_guard lock(impl_->mutex);
  if (impl_->active) (void)impl_->robot.stop();
  impl_->active.reset();
}

}  // namespace ignav::streaming::igtl
