// SPDX-License-Identifier: BSD-3-Clause
// The simulated needle robot on a stepped clock: its lifecycle enforced, trapezoidal moves, stop,
// refusal outside the limits (without moving), and a fault.
#include "ignav/sim/simulated_needle_robot.hpp"

#include <gtest/gtest.h>

namespace ignav::sim {
namespace {

using namespace std::chrono_literals;
using robot::RobotState;

struct Stepped {
  Clock::time_point t = Clock::time_point{} + 100s;
  SimulatedNeedleRobot robot;
  Stepped() : robot(SimulatedNeedleRobotOptions{.geometry = {}, .max_speed_mm_s = 10, .max_accel_mm_s2 = 40, .encoder_resolution_mm = 0.001,
                                                .clock = [this] { return t; }}) {}
  /// Connected and enabled, sent to q.
  void moving_to(const robot::Joints& q) {
    ASSERT_TRUE(robot.connect());
    ASSERT_TRUE(robot.enable());
    ASSERT_TRUE(robot.move_to(q));
  }
};

TEST(SimulatedNeedleRobot, ItsLifecycleIsEnforced) {
  Stepped s;
  auto& r = s.robot;
  EXPECT_EQ(r.move_to({1, 0, 1, 0}).error().code, Errc::device);
  EXPECT_EQ(r.enable().error().code, Errc::device);
  ASSERT_TRUE(r.connect());
  EXPECT_EQ(r.move_to({1, 0, 1, 0}).error().code, Errc::device) << "not enabled yet";
  ASSERT_TRUE(r.enable());
  EXPECT_EQ(r.status().state, RobotState::enabled);
  ASSERT_TRUE(r.disable());
  EXPECT_EQ(r.status().state, RobotState::connected);
  r.disconnect();
  EXPECT_EQ(r.status().state, RobotState::disconnected);
}

TEST(SimulatedNeedleRobot, MovesOnATrapezoidAndReadsBackWhereItIs) {
  Stepped s;
  auto& r = s.robot;
  s.moving_to({10, 0, 5, 0});
  // 10 mm at 10 mm/s with 40 mm/s^2: 0.25 s up, 0.75 s at speed, 0.25 s down: 1.25 s.
  s.t += 250ms;
  auto st = r.status();
  EXPECT_EQ(st.state, RobotState::moving);
  EXPECT_NEAR(st.joints[0], 1.25, 0.002);
  s.t += 1000ms;
  st = r.status();
  EXPECT_EQ(st.state, RobotState::enabled);
  EXPECT_NEAR(st.joints[0], 10.0, 1e-9);
  EXPECT_NEAR(st.joints[2], 5.0, 1e-9);
  EXPECT_LT((st.T_robot_holder.translation() - robot::holder_pose(r.geometry(), st.joints).translation()).norm(), 1e-12);
}

TEST(SimulatedNeedleRobot, StopHoldsWhereItIsAndALimitIsNeverPassed) {
  Stepped s;
  auto& r = s.robot;
  s.moving_to({10, 0, 10, 0});
  s.t += 500ms;
  ASSERT_TRUE(r.stop());
  const double held = r.status().joints[0];
  EXPECT_GT(held, 1.0);
  EXPECT_LT(held, 9.0);
  s.t += 5s;
  EXPECT_NEAR(r.status().joints[0], held, 1e-9);
  const auto refused = r.move_to({0, 0, 25, 0});
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::invalid_argument);
  EXPECT_NE(refused.error().message.find("x2"), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find("nearest"), std::string::npos) << refused.error().message;
  s.t += 5s;
  EXPECT_NEAR(r.status().joints[2], r.status().joints[0], 1e-9) << "it did not move";
}

TEST(SimulatedNeedleRobot, AFaultStopsItUntilReset) {
  Stepped s;
  auto& r = s.robot;
  s.moving_to({5, 5, 5, 5});
  s.t += 300ms;
  r.inject_fault("emergency stop pressed");
  const auto st = r.status();
  EXPECT_EQ(st.state, RobotState::fault);
  EXPECT_EQ(st.fault, "emergency stop pressed");
  const auto refused = r.move_to({0, 0, 0, 0});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("emergency stop"), std::string::npos);
  ASSERT_TRUE(r.reset());
  EXPECT_EQ(r.status().state, RobotState::connected);
}

}  // namespace
}  // namespace ignav::sim
