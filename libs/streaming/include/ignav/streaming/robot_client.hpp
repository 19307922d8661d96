// SPDX-License-Identifier: BSD-3-Clause
// A client of the needle robot's server (robot_server.hpp, docs/robot.md): each COMMAND sent with
// its own id and its RTS_COMMAND awaited, the replies checked (the server is as untrusted as any
// peer), and the streamed holder pose kept.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/robot/robot.hpp"

namespace ignav::streaming::igtl {

/// The robot as its server reports it (GetStatus).
struct RemoteRobotStatus {
  robot::RobotState state = robot::RobotState::disconnected;
  robot::Joints joints{};
  robot::Joints target{};
  std::string fault;
  bool in_control = false;  ///< whether this client holds control
};

/// What AlignToPath did: the joints commanded and how far the axis they reach is from the path.
struct RemoteAlignment {
  robot::Joints joints{};
  double residual_angle_deg = 0.0;
  double residual_offset_mm = 0.0;
};

class RobotClient {
 public:
  /// Errc::device when refused or unreachable, Errc::timeout.
  [[nodiscard]] static Result<std::unique_ptr<RobotClient>> connect(const std::string& host, std::uint16_t port,
                                                                    std::chrono::milliseconds timeout = std::chrono::seconds(5));
  ~RobotClient();
  RobotClient(const RobotClient&) = delete;
  RobotClient& operator=(const RobotClient&) = delete;

  /// Sends `name` with `args` (a JSON object) and returns the reply's content as sent, "ok" false
  /// included. Errc::timeout when no reply came in time, Errc::device when the connection is
  /// closed, Errc::protocol when the reply is not a JSON object with a boolean "ok".
  [[nodiscard]] Result<nlohmann::json> command(std::string_view name, const nlohmann::json& args = nlohmann::json::object(),
                                               std::chrono::milliseconds timeout = std::chrono::seconds(3));
  /// The same, with a refusal ("ok" false) an Errc::device error that carries the server's reason.
  [[nodiscard]] Result<nlohmann::json> call(std::string_view name, const nlohmann::json& args = nlohmann::json::object(),
                                            std::chrono::milliseconds timeout = std::chrono::seconds(3));

  [[nodiscard]] Result<void> request_control();
  [[nodiscard]] Result<void> release_control();
  [[nodiscard]] Result<void> stop();
  [[nodiscard]] Result<void> move_joints(const robot::Joints& q);
  /// entry and target in the robot frame, mm.
  [[nodiscard]] Result<RemoteAlignment> align_to_path(const Eigen::Vector3d& entry_robot, const Eigen::Vector3d& target_robot);
  [[nodiscard]] Result<RemoteRobotStatus> status();
  /// Polls the status until the robot rests (enabled, not moving) within tolerance_mm of `target`
  /// on every joint. Errc::device when it faults, stops short, or is moved elsewhere;
  /// Errc::timeout, with where it is, when it has not arrived in time. on_status sees every poll.
  [[nodiscard]] Result<RemoteRobotStatus> wait_until_reached(const robot::Joints& target, double tolerance_mm, std::chrono::milliseconds timeout,
                                                             const std::function<void(const RemoteRobotStatus&)>& on_status = {});

  /// The last NeedleHolderToRobot the server streamed, if any.
  [[nodiscard]] std::optional<Rigid3> holder_pose() const;
  /// The last STATUS the server streamed (in_control false: the stream does not say), if any.
  [[nodiscard]] std::optional<RemoteRobotStatus> streamed_status() const;
  [[nodiscard]] bool connected() const;
  void close();

  struct Impl;

 private:
  explicit RobotClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::streaming::igtl
