// SPDX-License-Identifier: BSD-3-Clause
// A robot, as the navigation drives it: a lifecycle like a Tracker's, enforced, and joint limits
// that no command passes.
//
//   disconnected --connect--> connected --enable--> enabled --move_to--> moving --(arrives)--> enabled
//   any --fault--> fault --reset--> connected;  stop: moving -> enabled at once (a safe state)
//
// A call out of turn fails with Errc::device naming the state; a command outside the limits fails
// with Errc::invalid_argument, the reason and the nearest allowed command, and the robot does not
// move.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"
#include "ignav/robot/needle_robot.hpp"

namespace ignav::robot {

enum class RobotState { disconnected, connected, enabled, moving, fault };
[[nodiscard]] std::string_view to_string(RobotState s) noexcept;
/// The state named as to_string names it; nullopt for anything else.
[[nodiscard]] std::optional<RobotState> robot_state_from(std::string_view name) noexcept;

struct RobotStatus {
  RobotState state = RobotState::disconnected;
  Joints joints{};          ///< the encoders' read-back
  Joints target{};          ///< the command being followed (the joints when not moving)
  Rigid3 T_robot_holder = Rigid3::Identity();
  std::string fault;        ///< why, in the fault state
  Clock::time_point stamp;  ///< when the read-back was taken
};

class NeedleRobot {
 public:
  virtual ~NeedleRobot() = default;
  virtual Result<void> connect() = 0;
  virtual Result<void> enable() = 0;
  /// Starts a move (returns at once); invalid_argument outside the limits, naming the joint and the
  /// nearest allowed command. A new command while moving starts from where the robot is.
  virtual Result<void> move_to(const Joints& q) = 0;
  /// Stops where it is now; from any state but disconnected and fault.
  virtual Result<void> stop() = 0;
  virtual Result<void> disable() = 0;
  virtual Result<void> reset() = 0;  ///< fault -> connected
  virtual void disconnect() = 0;
  [[nodiscard]] virtual RobotStatus status() = 0;
  [[nodiscard]] virtual const NeedleRobotGeometry& geometry() const = 0;
};

}  // namespace ignav::robot
