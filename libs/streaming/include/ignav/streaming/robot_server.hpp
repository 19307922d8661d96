// SPDX-License-Identifier: BSD-3-Clause
// The needle robot on the network (docs/robot.md has every message with an example): OpenIGTLink on
// its own port (18945 by default), with the study's active-client semantics.
//  - Any number of clients may connect. Each receives, at status_period, a STATUS (device "Robot":
//    code OK, or DISABLED / NOT_READY / HARDWARE_FAILURE with the state and the fault) and a
//    TRANSFORM NeedleHolderToRobot.
//  - A client sends COMMAND messages, its content JSON: RequestControl, ReleaseControl,
//    MoveJoints {"joints": [x1, y1, x2, y2]}, AlignToPath {"entry_mm": [x, y, z], "target_mm":
//    [x, y, z]} (robot frame), Stop, GetStatus. Each gets an RTS_COMMAND with the same id and name
//    and the content {"ok": true|false, "error": "..."} (with the status for GetStatus, the
//    alignment's residuals for AlignToPath).
//  - Only the client that holds control may move the robot; one at a time. Stop is anyone's, and
//    GetStatus. The active client's connection dropping stops the robot and frees control.
// The content is untrusted: anything that is not such a command is answered with ok false and the
// reason, and nothing moves.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "ignav/core/result.hpp"
#include "ignav/robot/robot.hpp"
#include "ignav/streaming/igtl_server.hpp"

namespace ignav::streaming::igtl {

inline constexpr std::uint16_t kRobotPort = 18945;

struct RobotServerOptions {
  RobotServerOptions() { server.port = kRobotPort; }
  ServerOptions server;  ///< port 18945 unless set
  std::chrono::milliseconds status_period{20};  ///< 50 Hz
};

class RobotServer {
 public:
  /// The robot must outlive the server. on_event sees the connections (and the commands, as messages).
  [[nodiscard]] static Result<std::unique_ptr<RobotServer>> start(robot::NeedleRobot& robot, const RobotServerOptions& options = {},
                                                                  EventHandler on_event = {});
  ~RobotServer();
  RobotServer(const RobotServer&) = delete;
  RobotServer& operator=(const RobotServer&) = delete;
  [[nodiscard]] std::uint16_t port() const;
  /// The client that holds control, if any.
  [[nodiscard]] std::optional<std::uint64_t> active_client() const;
  void stop();

  struct Impl;

 private:
  explicit RobotServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::streaming::igtl
