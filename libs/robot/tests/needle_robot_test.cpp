// SPDX-License-Identifier: BSD-3-Clause
// The needle robot's kinematics: the holder's axis through both stage points, alignment to a path
// within the limits, refusals beyond them with the joint and the amount, and the nearest command.
#include "ignav/robot/needle_robot.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace ignav::robot {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(NeedleRobot, TheHoldersAxisPassesThroughBothStagePoints) {
  const NeedleRobotGeometry g;
  const Joints q{3, -4, 8, 2};
  const Rigid3 T = holder_pose(g, q);
  const Eigen::Vector3d z = T.linear().col(2);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(3, -4, g.z_lower_mm), Eigen::Vector3d(8, 2, g.z_upper_mm)}) {
    const Eigen::Vector3d rel = p - T.translation();
    EXPECT_LT((rel - rel.dot(z) * z).norm(), 1e-9);
  }
  EXPECT_NEAR(T.translation().z(), g.z_lower_mm + g.holder_offset_mm, 1e-9);
  EXPECT_GT(z.z(), 0.0) << "z points up, from the lower stage to the upper";
  EXPECT_NEAR(T.linear().col(0).dot(Eigen::Vector3d::UnitX().cross(z)), 0.0, 1e-12) << "no roll: x stays in the plane of the robot's x and the axis";
  EXPECT_GT(T.linear().col(0).x(), 0.0);
  EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(NeedleRobot, AlignsTheAxisOnAnyReachablePath) {
  const NeedleRobotGeometry g;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  int reachable = 0;
  for (int k = 0; k < 200; ++k) {
    // Targets in the working region below the robot, paths within about 6 degrees of its z.
    const Eigen::Vector3d target(5 * u(rng), 5 * u(rng), -60 + 10 * u(rng));
    const Eigen::Vector3d entry = target + Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 1).normalized() * 50;
    const auto a = align_to_path(g, entry, target);
    ASSERT_TRUE(a);
    if (!a->reachable) continue;
    ++reachable;
    EXPECT_LT(a->residual_angle_rad, 1e-9);
    EXPECT_LT(a->residual_offset_mm, 1e-9);
    // The holder's axis contains the target and points at the entry.
    const Rigid3 T = holder_pose(g, a->joints);
    const Eigen::Vector3d z = T.linear().col(2);
    const Eigen::Vector3d rel = target - T.translation();
    EXPECT_LT((rel - rel.dot(z) * z).norm(), 1e-9);
    EXPECT_GT(z.dot(entry - target), 0.0);
  }
  EXPECT_GT(reachable, 150);
}

TEST(NeedleRobot, RefusesBeyondTheTravelAndTheTiltNamingWhichAndHowFar) {
  const NeedleRobotGeometry g;
  auto c = check_limits(g, {0, 0, 23.5, 0});
  EXPECT_FALSE(c.within);
  EXPECT_NE(c.reason.find("x2"), std::string::npos) << c.reason;
  EXPECT_NE(c.reason.find("4.50 mm beyond"), std::string::npos) << c.reason;
  EXPECT_DOUBLE_EQ(c.nearest[2], 19.0);
  // Within the travel, but tilted 38 deg: brought back to 30 about the midpoint.
  c = check_limits(g, {-19, 0, 19, 0});
  EXPECT_FALSE(c.within);
  EXPECT_NE(c.reason.find("tilts"), std::string::npos) << c.reason;
  const Eigen::Vector3d d(c.nearest[2] - c.nearest[0], c.nearest[3] - c.nearest[1], g.z_upper_mm - g.z_lower_mm);
  EXPECT_NEAR(std::atan2(d.head<2>().norm(), d.z()), 30 * kDeg, 1e-9);
  EXPECT_NEAR(c.nearest[0] + c.nearest[2], 0.0, 1e-9);
  EXPECT_TRUE(check_limits(g, c.nearest).within);
  EXPECT_FALSE(check_limits(g, {NAN, 0, 0, 0}).within);
  // A path far to the side is refused, with the nearest command's residuals.
  const auto a = align_to_path(g, Eigen::Vector3d(60, 0, 10), Eigen::Vector3d(60, 0, -80));
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->reachable);
  EXPECT_NE(a->reason.find("beyond"), std::string::npos);
  EXPECT_NEAR(a->residual_offset_mm, 60 - 19, 1e-6);
  EXPECT_TRUE(check_limits(g, a->joints).within);
}

TEST(NeedleRobot, BadPathsAreNamed) {
  const NeedleRobotGeometry g;
  EXPECT_FALSE(align_to_path(g, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 2, 3)));
  EXPECT_FALSE(align_to_path(g, Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(40, 0, 5)));
  EXPECT_FALSE(align_to_path(g, Eigen::Vector3d(NAN, 0, 5), Eigen::Vector3d(0, 0, 0)));
}

}  // namespace
}  // namespace ignav::robot
