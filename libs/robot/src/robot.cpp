// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/robot/robot.hpp"

namespace ignav::robot {

std::string_view to_string(RobotState s) noexcept {
  switch (s) {
    case RobotState::disconnected: return "disconnected";
    case RobotState::connected: return "connected";
    case RobotState::enabled: return "enabled";
    case RobotState::moving: return "moving";
    case RobotState::fault: return "fault";
  }
  return "?";
}

std::optional<RobotState> robot_state_from(std::string_view name) noexcept {
  for (const auto s : {RobotState::disconnected, RobotState::connected, RobotState::enabled, RobotState::moving, RobotState::fault})
    if (to_string(s) == name) return s;
  return std::nullopt;
}

}  // namespace ignav::robot
