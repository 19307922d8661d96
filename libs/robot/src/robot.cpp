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

}  // namespace ignav::robot
