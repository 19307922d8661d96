// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_needle_robot.hpp"

#include <cmath>

#include <fmt/format.h>

namespace ignav::sim {

using robot::Joints;
using robot::RobotState;

namespace {

/// Distance covered after t seconds of a rest-to-rest move of length d at speed v and acceleration a.
double trapezoid(double d, double v, double a, double t) {
  const double sign = d < 0 ? -1.0 : 1.0;
  d = std::abs(d);
  if (d == 0) return 0.0;
  double t_acc = v / a, d_acc = 0.5 * a * t_acc * t_acc;
  double cruise = 0;
  if (2 * d_acc > d) {  // never reaches full speed: a triangle
    t_acc = std::sqrt(d / a);
    d_acc = 0.5 * d;
    v = a * t_acc;
  } else {
    cruise = (d - 2 * d_acc) / v;
  }
  const double total = 2 * t_acc + cruise;
  if (t <= 0) return 0.0;
  if (t >= total) return sign * d;
  if (t < t_acc) return sign * 0.5 * a * t * t;
  if (t < t_acc + cruise) return sign * (d_acc + v * (t - t_acc));
  const double left = total - t;
  return sign * (d - 0.5 * a * left * left);
}

}  // namespace

SimulatedNeedleRobot::SimulatedNeedleRobot(SimulatedNeedleRobotOptions options) : options_(std::move(options)) {}

Clock::time_point SimulatedNeedleRobot::now() const { return options_.clock ? options_.clock() : Clock::now(); }

std::pair<Joints, bool> SimulatedNeedleRobot::position_at(Clock::time_point t) const {
  if (state_ != RobotState::moving) return {from_, true};
  const double s = std::chrono::duration<double>(t - start_).count();
  Joints q{};
  bool arrived = true;
  for (std::size_t j = 0; j < 4; ++j) {
    q[j] = from_[j] + trapezoid(to_[j] - from_[j], options_.max_speed_mm_s, options_.max_accel_mm_s2, s);
    arrived = arrived && std::abs(q[j] - to_[j]) < 1e-12;
  }
  return {q, arrived};
}

void SimulatedNeedleRobot::settle(Clock::time_point t) {
  if (state_ != RobotState::moving) return;
  const auto [q, arrived] = position_at(t);
  if (!arrived) return;
  from_ = q;
  state_ = RobotState::enabled;
}

Result<void> SimulatedNeedleRobot::expect(RobotState wanted, std::string_view action) const {
  if (state_ == wanted) return {};
  return fail(Errc::device, fmt::format("cannot {}: the robot is {}{}, not {}", action, robot::to_string(state_),
                                        fault_.empty() ? "" : fmt::format(" ({})", fault_), robot::to_string(wanted)));
}

Result<void> SimulatedNeedleRobot::connect() {
  std::lock_guard lock(mutex_);
  if (auto ok = expect(RobotState::disconnected, "connect"); !ok) return ok;
  state_ = RobotState::connected;
  return {};
}

Result<void> SimulatedNeedleRobot::enable() {
  std::lock_guard lock(mutex_);
  if (auto ok = expect(RobotState::connected, "enable"); !ok) return ok;
  state_ = RobotState::enabled;
  return {};
}

Result<void> SimulatedNeedleRobot::move_to(const Joints& q) {
  std::lock_guard lock(mutex_);
  const auto t = now();
  settle(t);
  if (state_ != RobotState::moving)
    if (auto ok = expect(RobotState::enabled, "move"); !ok) return ok;
  const auto limits = robot::check_limits(options_.geometry, q);
  if (!limits.within)
    return fail(Errc::invalid_argument, fmt::format("refused: {}; the nearest allowed command is ({:.2f}, {:.2f}, {:.2f}, {:.2f}) mm", limits.reason,
                                                    limits.nearest[0], limits.nearest[1], limits.nearest[2], limits.nearest[3]));
  from_ = position_at(t).first;  // a new command starts from where the robot is
  to_ = q;
  start_ = t;
  state_ = RobotState::moving;
  return {};
}

Result<void> SimulatedNeedleRobot::stop() {
  std::lock_guard lock(mutex_);
  if (state_ == RobotState::disconnected || state_ == RobotState::fault) return expect(RobotState::enabled, "stop");
  if (state_ == RobotState::moving) {
    from_ = position_at(now()).first;
    state_ = RobotState::enabled;
  }
  return {};
}

Result<void> SimulatedNeedleRobot::disable() {
  std::lock_guard lock(mutex_);
  settle(now());
  if (auto ok = expect(RobotState::enabled, "disable"); !ok) return ok;
  state_ = RobotState::connected;
  return {};
}

Result<void> SimulatedNeedleRobot::reset() {
  std::lock_guard lock(mutex_);
  if (auto ok = expect(RobotState::fault, "reset"); !ok) return ok;
  fault_.clear();
  state_ = RobotState::connected;
  return {};
}

void SimulatedNeedleRobot::disconnect() {
  std::lock_guard lock(mutex_);
  if (state_ == RobotState::moving) from_ = position_at(now()).first;
  state_ = RobotState::disconnected;
}

void SimulatedNeedleRobot::inject_fault(std::string why) {
  std::lock_guard lock(mutex_);
  if (state_ == RobotState::moving) from_ = position_at(now()).first;
  state_ = RobotState::fault;
  fault_ = std::move(why);
}

robot::RobotStatus SimulatedNeedleRobot::status() {
  std::lock_guard lock(mutex_);
  const auto t = now();
  settle(t);
  robot::RobotStatus s;
  s.state = state_;
  const Joints q = position_at(t).first;
  const double r = options_.encoder_resolution_mm;
  for (std::size_t j = 0; j < 4; ++j) s.joints[j] = r > 0 ? r * std::round(q[j] / r) : q[j];
  s.target = state_ == RobotState::moving ? to_ : s.joints;
  s.T_robot_holder = robot::holder_pose(options_.geometry, s.joints);
  s.fault = fault_;
  s.stamp = t;
  return s;
}

}  // namespace ignav::sim
