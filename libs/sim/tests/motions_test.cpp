// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/motions.hpp"

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {
namespace {

Rigid3 at(double x) {
  Rigid3 T = Rigid3::Identity();
  T.translation() = Eigen::Vector3d(x, 0, 0);
  return T;
}

/// Moves along x at 10 mm/s for duration_s, starting at x0.
class Slide final : public Motion {
 public:
  Slide(double x0, double duration_s) : x0_(x0), duration_s_(duration_s) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override { return at(x0_ + 10 * t_s); }
  [[nodiscard]] double duration_s() const override { return duration_s_; }

 private:
  double x0_, duration_s_;
};

double x_of(const Motion& m, double t) { return m.T_tracker_tool(t).translation().x(); }

TEST(Motions, ASequencePlaysItsPartsInTurnAndTheLastOneOn) {
  const auto s = sequence({std::make_shared<Slide>(0, 2), std::make_shared<Slide>(100, 1), std::make_shared<Slide>(200, 1)});
  EXPECT_DOUBLE_EQ(x_of(*s, 1.0), 10);    // first part, 1 s in
  EXPECT_DOUBLE_EQ(x_of(*s, 2.5), 105);   // second part, 0.5 s in
  EXPECT_DOUBLE_EQ(x_of(*s, 13.0), 300);  // the last part goes on past its duration
  EXPECT_TRUE(sequence({})->T_tracker_tool(3.0).isApprox(Rigid3::Identity()));
}

TEST(Motions, ALoopStartsAgainAtItsEnd) {
  const auto l = looped(std::make_shared<Slide>(0, 2));
  EXPECT_DOUBLE_EQ(x_of(*l, 0.5), 5);
  EXPECT_DOUBLE_EQ(x_of(*l, 2.5), 5);
  EXPECT_DOUBLE_EQ(x_of(*l, 4.5), 5);
  EXPECT_DOUBLE_EQ(x_of(*l, -1.0), 0) << "before the start: the first pose";
}

TEST(Motions, AHeldMotionWaitsAtItsFirstPoseUntilStarted) {
  HeldMotion held(std::make_shared<Slide>(0, 10));
  EXPECT_DOUBLE_EQ(x_of(held, 5.0), 0);
  held.start();
  EXPECT_DOUBLE_EQ(x_of(held, 7.0), 0) << "it plays from its start at the first pose asked after start()";
  EXPECT_DOUBLE_EQ(x_of(held, 8.0), 10);
}

TEST(Motions, ATouchRestsTheTipOnThePointForTheHold) {
  const Eigen::Vector3d tip(0, -100, 0);
  TouchableMotion pointer(std::make_shared<Slide>(0, 100), tip);
  EXPECT_DOUBLE_EQ(x_of(pointer, 1.0), 10);
  const Eigen::Vector3d target(50, 20, 300);
  pointer.touch(target, 2.0);
  for (double t : {3.0, 4.0, 5.0}) EXPECT_TRUE((pointer.T_tracker_tool(t) * tip).isApprox(target)) << "t = " << t;
  EXPECT_DOUBLE_EQ(x_of(pointer, 5.5), 55) << "back to its own motion after the hold";
}

}  // namespace
}  // namespace ignav::sim
