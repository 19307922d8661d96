// SPDX-License-Identifier: BSD-3-Clause
// The needle robot's simulated twin: each joint follows a trapezoidal profile (its own speed and
// acceleration limits) from where it is to where it is sent, the encoders read back the position
// to their resolution, and the holder's pose follows from the kinematics at every instant. No
// thread: the motion is evaluated on the clock when the status is asked for. The clock may be
// given, for tests that step time.
#pragma once

#include <functional>
#include <mutex>

#include "ignav/robot/robot.hpp"

namespace ignav::sim {

struct SimulatedNeedleRobotOptions {
  robot::NeedleRobotGeometry geometry;
  double max_speed_mm_s = 10.0;
  double max_accel_mm_s2 = 40.0;
  double encoder_resolution_mm = 0.001;
  std::function<Clock::time_point()> clock;  ///< empty: Clock::now
};

class SimulatedNeedleRobot final : public robot::NeedleRobot {
 public:
  explicit SimulatedNeedleRobot(SimulatedNeedleRobotOptions options = {});
  Result<void> connect() override;
  Result<void> enable() override;
  Result<void> move_to(const robot::Joints& q) override;
  Result<void> stop() override;
  Result<void> disable() override;
  Result<void> reset() override;
  void disconnect() override;
  [[nodiscard]] robot::RobotStatus status() override;
  [[nodiscard]] const robot::NeedleRobotGeometry& geometry() const override { return options_.geometry; }
  /// Puts the robot in the fault state (a lost encoder, an emergency stop pressed).
  void inject_fault(std::string why);

 private:
  [[nodiscard]] Clock::time_point now() const;
  /// Where each joint is at t, and whether every one has arrived.
  std::pair<robot::Joints, bool> position_at(Clock::time_point t) const;
  void settle(Clock::time_point t);  ///< moving -> enabled when arrived; under the mutex
  Result<void> expect(robot::RobotState wanted, std::string_view action) const;

  SimulatedNeedleRobotOptions options_;
  mutable std::mutex mutex_;
  robot::RobotState state_ = robot::RobotState::disconnected;
  robot::Joints from_{}, to_{};
  Clock::time_point start_{};
  std::string fault_;
};

}  // namespace ignav::sim
