// SPDX-License-Identifier: BSD-3-Clause
// The UR5's forward kinematics against its published zero pose, the Jacobian against finite
// differences, inverse kinematics round trips over random poses and seeds, limits, unreachable
// poses and bad input.
#include "ignav/robot/serial_arm.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::robot {
namespace {

TEST(SerialArm, Ur5ZeroPoseIsThePublishedOne) {
  const std::vector<double> zero(6, 0.0);
  const auto T = forward_kinematics(ur5(), zero);
  ASSERT_TRUE(T);
  // a2 + a3 along x, -(d4 + d6) along y, d1 - d5 along z.
  EXPECT_NEAR(T->translation().x(), -817.25, 1e-9);
  EXPECT_NEAR(T->translation().y(), -191.45, 1e-9);
  EXPECT_NEAR(T->translation().z(), -5.491, 1e-9);
}

TEST(SerialArm, JacobianMatchesFiniteDifferences) {
  const SerialArm arm = ur5();
  const std::vector<double> q{0.3, -1.1, 1.4, -0.7, 1.2, 0.5};
  const auto J = jacobian(arm, q);
  const Rigid3 T0 = *forward_kinematics(arm, q);
  for (int i = 0; i < 6; ++i) {
    std::vector<double> dq = q;
    dq[static_cast<std::size_t>(i)] += 1e-7;
    const Rigid3 T1 = *forward_kinematics(arm, dq);
    const Eigen::Vector3d v = (T1.translation() - T0.translation()) / 1e-7;
    const Eigen::Vector3d w = so3_log(T1.linear() * T0.linear().transpose()) / 1e-7;
    EXPECT_LT((v - J.col(i).head<3>()).norm(), 1e-4) << i;
    EXPECT_LT((w - J.col(i).tail<3>()).norm(), 1e-6) << i;
  }
}

TEST(SerialArm, InverseKinematicsRoundTripsNearTheSeed) {
  const SerialArm arm = ur5();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-2.5, 2.5), nudge(-0.2, 0.2);
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<double> q(6), seed(6);
    for (int i = 0; i < 6; ++i) {
      q[static_cast<std::size_t>(i)] = angle(rng);
      seed[static_cast<std::size_t>(i)] = q[static_cast<std::size_t>(i)] + nudge(rng);
    }
    const Rigid3 target = *forward_kinematics(arm, q);
    const auto s = inverse_kinematics(arm, target, seed);
    ASSERT_TRUE(s) << s.error().message;
    const Rigid3 reached = *forward_kinematics(arm, s->q_rad);
    EXPECT_LT((reached.translation() - target.translation()).norm(), 1e-5);
    EXPECT_LT(so3_log(reached.linear() * target.linear().transpose()).norm(), 1e-8);
    // Near the seed, the solution is the one it came from (not another of the arm's 8 branches).
    double d = 0;
    for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(s->q_rad[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)]));
    if (d < 1e-5) ++solved;
  }
  EXPECT_GE(solved, 38);
}

TEST(SerialArm, InverseKinematicsFindsABranchFromAFarSeed) {
  const SerialArm arm = ur5();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  const std::vector<double> home{0, -1.57, 1.57, -1.57, -1.57, 0};
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<double> q(6);
    for (auto& x : q) x = angle(rng);
    const Rigid3 target = *forward_kinematics(arm, q);
    const auto s = inverse_kinematics(arm, target, home);
    ASSERT_TRUE(s) << trial << ": " << s.error().message;
    EXPECT_LT((forward_kinematics(arm, s->q_rad)->translation() - target.translation()).norm(), 1e-5);
  }
}

TEST(SerialArm, RefusesWhatItCannotReachOrDo) {
  const SerialArm arm = ur5();
  const std::vector<double> zero(6, 0.0);
  Rigid3 far = Rigid3::Identity();
  far.translation() = Eigen::Vector3d(2000, 0, 0);  // beyond its 0.95 m reach
  const auto s = inverse_kinematics(arm, far, zero);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, Errc::ill_conditioned);
  EXPECT_NE(s.error().message.find("cannot reach"), std::string::npos) << s.error().message;
  EXPECT_FALSE(forward_kinematics(arm, std::vector<double>(5, 0.0)));
  EXPECT_FALSE(forward_kinematics(arm, std::vector<double>{0, 0, std::nan(""), 0, 0, 0}));
  Rigid3 nan = Rigid3::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_FALSE(inverse_kinematics(arm, nan, zero));
  const auto limits = check_arm_limits(arm, std::vector<double>{0, 0, 7.0, 0, 0, 0});
  ASSERT_FALSE(limits);
  EXPECT_NE(limits.error().message.find("joint 3"), std::string::npos) << limits.error().message;
  EXPECT_TRUE(check_arm_limits(arm, zero));
}

TEST(SerialArm, AsBuiltDiffersFromNominalByItsTolerances) {
  const SerialArm nominal = ur5(), built = perturbed(nominal, 0.2, 0.001, 5);
  const std::vector<double> q{0.3, -1.1, 1.4, -0.7, 1.2, 0.5};
  const double off = (forward_kinematics(nominal, q)->translation() - forward_kinematics(built, q)->translation()).norm();
  EXPECT_GT(off, 0.1);
  EXPECT_LT(off, 5.0);
  EXPECT_EQ(perturbed(nominal, 0.2, 0.001, 5).links[1].a_mm, built.links[1].a_mm);
}

}  // namespace
}  // namespace ignav::robot
