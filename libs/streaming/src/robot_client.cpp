// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/robot_client.hpp"

#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "ignav/streaming/igtl_server.hpp"
#include "ignav/streaming/tracking_messages.hpp"

namespace ignav::streaming::igtl {

using nlohmann::json;

namespace {

Result<robot::Joints> joints_in(const json& doc, const char* key) {
  if (!doc.contains(key) || !doc[key].is_array() || doc[key].size() != 4)
    return fail(Errc::protocol, fmt::format("the robot's reply has no \"{}\" of four joints", key));
  robot::Joints q{};
  for (std::size_t j = 0; j < 4; ++j) {
    const auto& v = doc[key][j];
    if (!v.is_number() || !std::isfinite(v.get<double>())) return fail(Errc::protocol, fmt::format("the robot's \"{}\" must hold four finite numbers", key));
    q[j] = v.get<double>();
  }
  return q;
}

double number_or(const json& doc, const char* key, double otherwise) {
  return doc.contains(key) && doc[key].is_number() ? doc[key].get<double>() : otherwise;
}

std::string joints_text(const robot::Joints& q) { return fmt::format("[{:.2f}, {:.2f}, {:.2f}, {:.2f}] mm", q[0], q[1], q[2], q[3]); }

}  // namespace

namespace {

/// The status object the server sends (in GetStatus's reply and in each STATUS), checked.
Result<RemoteRobotStatus> parse_status(const json& s) {
  if (!s.is_object() || !s.contains("state") || !s["state"].is_string()) return fail(Errc::protocol, "the robot's status has no \"state\"");
  const auto state = robot::robot_state_from(s["state"].get<std::string>());
  if (!state) return fail(Errc::protocol, fmt::format("the robot's state '{}' is not one that ignav knows", s["state"].get<std::string>()));
  RemoteRobotStatus out;
  out.state = *state;
  auto q = joints_in(s, "joints_mm");
  if (!q) return std::unexpected(q.error());
  out.joints = *q;
  auto t = joints_in(s, "target_mm");
  if (!t) return std::unexpected(t.error());
  out.target = *t;
  if (s.contains("fault") && s["fault"].is_string()) out.fault = s["fault"].get<std::string>();
  return out;
}

}  // namespace

struct RobotClient::Impl {
  std::unique_ptr<Client> client;
  mutable std::mutex mutex;
  std::condition_variable replied;
  std::map<std::uint32_t, std::string> replies;  ///< by command id, the content as received
  std::uint32_t next_id = 1;
  std::optional<Rigid3> holder;
  std::optional<RemoteRobotStatus> streamed;
  bool closed = false;

  void on_event(const ConnectionEvent& e) {
    std::lock_guard lock(mutex);
    if (e.kind == ConnectionEvent::Kind::closed) {
      closed = true;
      replied.notify_all();
      return;
    }
    if (e.kind != ConnectionEvent::Kind::message) return;
    const auto& type = e.message.header.type;
    if (type == "TRANSFORM") {
      auto pose = received_pose(e.message);
      if (pose && pose->from.name == "NeedleHolder" && pose->to.name == "Robot" && pose->status == ToolStatus::ok) holder = pose->T_to_from;
      return;
    }
    if (type == "STATUS" && e.message.header.device_name == "Robot") {
      auto st = decode_status(e.message.content);
      if (!st) return;
      const auto doc = json::parse(st->message, nullptr, false);
      if (auto parsed = parse_status(doc)) streamed = *parsed;
      return;
    }
    if (type != "RTS_COMMAND") return;
    auto c = decode_command(e.message.content);
    if (!c) return;
    replies[c->id] = std::move(c->content);
    replied.notify_all();
  }
};

RobotClient::RobotClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotClient::~RobotClient() { close(); }

Result<std::unique_ptr<RobotClient>> RobotClient::connect(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout) {
  auto impl = std::make_unique<Impl>();
  Impl* raw = impl.get();
  auto client = Client::connect(host, port, [raw](const ConnectionEvent& e) { raw->on_event(e); }, timeout);
  if (!client) return std::unexpected(client.error());
  impl->client = std::move(*client);
  return std::unique_ptr<RobotClient>(new RobotClient(std::move(impl)));
}

Result<json> RobotClient::command(std::string_view name, const json& args, std::chrono::milliseconds timeout) {
  if (!args.is_object()) return fail(Errc::invalid_argument, fmt::format("the arguments of {} must be a JSON object", name));
  std::uint32_t id = 0;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->closed) return fail(Errc::device, "the connection to the robot is closed");
    id = impl_->next_id++;
  }
  auto content = encode_command({id, std::string(name), 3, args.dump()});
  if (!content) return std::unexpected(content.error());
  Message m;
  m.header.type = "COMMAND";
  m.header.device_name = "ignav";
  m.content = std::move(*content);
  auto bytes = encode_message(m);
  if (!bytes) return std::unexpected(bytes.error());
  if (!impl_->client->send(std::make_shared<const Bytes>(std::move(*bytes)))) return fail(Errc::device, "the connection to the robot is closed");
  std::unique_lock lock(impl_->mutex);
  if (!impl_->replied.wait_for(lock, timeout, [&] { return impl_->closed || impl_->replies.contains(id); }))
    return fail(Errc::timeout, fmt::format("the robot did not answer {} within {} ms", name, timeout.count()));
  const auto it = impl_->replies.find(id);
  if (it == impl_->replies.end()) return fail(Errc::device, fmt::format("the connection to the robot closed before it answered {}", name));
  auto reply = json::parse(it->second, nullptr, false);
  impl_->replies.erase(it);
  if (reply.is_discarded() || !reply.is_object() || !reply.contains("ok") || !reply["ok"].is_boolean())
    return fail(Errc::protocol, fmt::format("the robot's reply to {} is not a JSON object with a boolean \"ok\"", name));
  return reply;
}

Result<json> RobotClient::call(std::string_view name, const json& args, std::chrono::milliseconds timeout) {
  auto reply = command(name, args, timeout);
  if (!reply) return reply;
  if (!(*reply)["ok"].get<bool>()) {
    const auto& why = (*reply).value("error", json{});
    return fail(Errc::device, fmt::format("the robot refused {}: {}", name, why.is_string() ? why.get<std::string>() : std::string("(no reason given)")));
  }
  return reply;
}

namespace {
Result<void> as_void(const Result<json>& r) {
  if (!r) return std::unexpected(r.error());
  return {};
}
}  // namespace

Result<void> RobotClient::request_control() { return as_void(call("RequestControl")); }
Result<void> RobotClient::release_control() { return as_void(call("ReleaseControl")); }
Result<void> RobotClient::stop() { return as_void(call("Stop")); }
Result<void> RobotClient::move_joints(const robot::Joints& q) { return as_void(call("MoveJoints", {{"joints", q}})); }

Result<RemoteAlignment> RobotClient::align_to_path(const Eigen::Vector3d& entry, const Eigen::Vector3d& target) {
  auto reply = call("AlignToPath", {{"entry_mm", {entry.x(), entry.y(), entry.z()}}, {"target_mm", {target.x(), target.y(), target.z()}}});
  if (!reply) return std::unexpected(reply.error());
  auto q = joints_in(*reply, "joints_mm");
  if (!q) return std::unexpected(q.error());
  return RemoteAlignment{*q, number_or(*reply, "residual_angle_deg", std::nan("")), number_or(*reply, "residual_offset_mm", std::nan(""))};
}

Result<RemoteRobotStatus> RobotClient::status() {
  auto reply = call("GetStatus");
  if (!reply) return std::unexpected(reply.error());
  auto out = parse_status((*reply).value("status", json{}));
  if (!out) return out;
  out->in_control = (*reply).contains("in_control") && (*reply)["in_control"].is_boolean() && (*reply)["in_control"].get<bool>();
  return out;
}

std::optional<RemoteRobotStatus> RobotClient::streamed_status() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->streamed;
}

Result<RemoteRobotStatus> RobotClient::wait_until_reached(const robot::Joints& target, double tolerance_mm, std::chrono::milliseconds timeout,
                                                          const std::function<void(const RemoteRobotStatus&)>& on_status) {
  if (!(tolerance_mm > 0.0)) return fail(Errc::invalid_argument, fmt::format("the tolerance must be positive, not {} mm", tolerance_mm));
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const auto off = [&](const robot::Joints& q) {
    double worst = 0.0;
    for (std::size_t j = 0; j < 4; ++j) worst = std::max(worst, std::abs(q[j] - target[j]));
    return worst;
  };
  while (true) {
    auto s = status();
    if (!s) return s;
    if (on_status) on_status(*s);
    if (s->state == robot::RobotState::fault) return fail(Errc::device, fmt::format("the robot faulted on its way: {}", s->fault));
    if (s->state == robot::RobotState::disconnected || s->state == robot::RobotState::connected)
      return fail(Errc::device, fmt::format("the robot is {} (not enabled) at {}", robot::to_string(s->state), joints_text(s->joints)));
    if (s->state == robot::RobotState::moving && off(s->target) > tolerance_mm)
      return fail(Errc::device, fmt::format("the robot was sent elsewhere ({}) before it reached {}", joints_text(s->target), joints_text(target)));
    if (s->state == robot::RobotState::enabled) {
      if (off(s->joints) <= tolerance_mm) return s;
      return fail(Errc::device, fmt::format("the robot stopped at {}, {:.2f} mm short of {}", joints_text(s->joints), off(s->joints), joints_text(target)));
    }
    if (std::chrono::steady_clock::now() >= deadline)
      return fail(Errc::timeout, fmt::format("the robot has not reached {} in {} ms: it is at {}", joints_text(target), timeout.count(), joints_text(s->joints)));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::optional<Rigid3> RobotClient::holder_pose() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->holder;
}

bool RobotClient::connected() const { return impl_ && impl_->client && impl_->client->connected(); }

void RobotClient::close() {
  if (impl_ && impl_->client) impl_->client->close();
}

}  // namespace ignav::streaming::igtl
