// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/navigation/guidance.hpp"

#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace ignav::navigation {
namespace {

using namespace std::chrono_literals;

Rigid3 random_pose(std::mt19937& rng, double spread_mm) {
  std::normal_distribution<double> n(0.0, 1.0);
  Rigid3 T = Rigid3::Identity();
  T.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  T.translation() = spread_mm * Eigen::Vector3d(n(rng), n(rng), n(rng));
  return T;
}

TrackingFrame frame_of(Clock::time_point stamp, const Rigid3& T_tracker_pointer, const Rigid3& T_tracker_reference,
                       ToolStatus pointer = ToolStatus::ok, ToolStatus reference = ToolStatus::ok) {
  TrackingFrame f;
  f.stamp = stamp;
  f.tools = {{FrameId{"Stylus"}, T_tracker_pointer, pointer, 0.1}, {FrameId{"Reference"}, T_tracker_reference, reference, 0.1}};
  return f;
}

PointerSetup setup_with(std::mt19937& rng) {
  PointerSetup s;
  s.p_pointer_tip = {3.0, -2.0, -160.0};
  s.T_image_reference = random_pose(rng, 100.0);
  return s;
}

TEST(Guidance, TipInTheImageFollowsTheChainExactly) {
  std::mt19937 rng(1);
  const PointerSetup s = setup_with(rng);
  const Rigid3 pointer = random_pose(rng, 500), reference = random_pose(rng, 500);
  const Clock::time_point t0{};
  const auto v = locate_pointer(frame_of(t0, pointer, reference), t0 + 10ms, s);
  ASSERT_EQ(v.visibility, Visibility::ok);
  const Eigen::Vector3d expected = s.T_image_reference * (reference.inverse() * (pointer * s.p_pointer_tip));
  EXPECT_LT((v.tip_image - expected).norm(), 1e-9);
  EXPECT_EQ(v.age, 10ms);
  // It points from its origin to its tip.
  const Eigen::Vector3d origin = s.T_image_reference * (reference.inverse() * pointer.translation());
  EXPECT_LT((v.pointing_image - (expected - origin).normalized()).norm(), 1e-9);
}

// Moving the camera (every pose seen through one more rigid motion) or moving the patient with
// its reference and the pointer on it changes nothing in the image: the dynamic reference frame.
TEST(Guidance, MovingTheCameraOrThePatientKeepsTheImagePosition) {
  for (std::uint32_t seed = 1; seed <= 50; ++seed) {
    std::mt19937 rng(seed);
    const PointerSetup s = setup_with(rng);
    const Rigid3 pointer = random_pose(rng, 500), reference = random_pose(rng, 500), camera_move = random_pose(rng, 300);
    const Clock::time_point t0{};
    const auto before = locate_pointer(frame_of(t0, pointer, reference), t0, s);
    const auto after = locate_pointer(frame_of(t0, camera_move * pointer, camera_move * reference), t0, s);
    ASSERT_EQ(after.visibility, Visibility::ok);
    EXPECT_LT((before.tip_image - after.tip_image).norm(), 1e-8) << "seed " << seed;
    EXPECT_LT((before.pointing_image - after.pointing_image).norm(), 1e-10) << "seed " << seed;
  }
}

TEST(Guidance, WithoutAReferenceTheTrackerFrameIsTheReference) {
  std::mt19937 rng(2);
  PointerSetup s = setup_with(rng);
  s.reference = FrameId{""};
  const Rigid3 pointer = random_pose(rng, 500);
  const Clock::time_point t0{};
  const auto v = locate_pointer(frame_of(t0, pointer, Rigid3::Identity(), ToolStatus::ok, ToolStatus::missing), t0, s);
  ASSERT_EQ(v.visibility, Visibility::ok);
  EXPECT_LT((v.tip_image - s.T_image_reference * (pointer * s.p_pointer_tip)).norm(), 1e-9);
}

TEST(Guidance, APoseThatCannotBeShownAsCurrentSaysWhy) {
  std::mt19937 rng(3);
  const PointerSetup s = setup_with(rng);
  const Rigid3 pointer = random_pose(rng, 500), reference = random_pose(rng, 500);
  const Clock::time_point t0{};
  EXPECT_EQ(locate_pointer(std::nullopt, t0, s).visibility, Visibility::no_data);
  EXPECT_EQ(locate_pointer(frame_of(t0, pointer, reference, ToolStatus::missing), t0, s).visibility, Visibility::pointer_not_seen);
  EXPECT_EQ(locate_pointer(frame_of(t0, pointer, reference, ToolStatus::out_of_view), t0, s).visibility, Visibility::pointer_not_seen);
  EXPECT_EQ(locate_pointer(frame_of(t0, pointer, reference, ToolStatus::ambiguous), t0, s).visibility, Visibility::pointer_not_seen);
  EXPECT_EQ(locate_pointer(frame_of(t0, pointer, reference, ToolStatus::ok, ToolStatus::invalid), t0, s).visibility,
            Visibility::reference_not_seen);
  // Fresh up to the validity window, stale beyond it: the clock decides, not the tracker.
  EXPECT_EQ(locate_pointer(frame_of(t0, pointer, reference), t0 + s.validity, s).visibility, Visibility::ok);
  const auto stale = locate_pointer(frame_of(t0, pointer, reference), t0 + s.validity + 1ms, s);
  EXPECT_EQ(stale.visibility, Visibility::stale);
  EXPECT_EQ(stale.age, s.validity + 1ms);
  EXPECT_EQ(stale.tip_image, Eigen::Vector3d::Zero()) << "a stale pose must not carry a position to show";
  // A frame without the pointer at all (a tools file that does not name it).
  TrackingFrame other;
  other.stamp = t0;
  EXPECT_EQ(locate_pointer(other, t0, s).visibility, Visibility::pointer_not_seen);
}

TEST(Guidance, DistanceAndDirectionToAPoint) {
  const auto g = guide_to_point({1, 2, 3}, {4, 6, 3});
  EXPECT_DOUBLE_EQ(g.distance_mm, 5.0);
  EXPECT_EQ(g.tip_to_target, Eigen::Vector3d(3, 4, 0));
}

TEST(Guidance, AlongATrajectory) {
  const Eigen::Vector3d entry(0, 0, 100), target(0, 0, 0), down(0, 0, -1);
  // On the line, halfway, pointing along it.
  auto g = guide_along({0, 0, 50}, down, entry, target);
  EXPECT_NEAR(g.depth_to_target_mm, 50, 1e-12);
  EXPECT_NEAR(g.lateral_mm, 0, 1e-12);
  EXPECT_NEAR(g.angle_rad, 0, 1e-12);
  // Off the line by (3, 4): 5 mm lateral, the way back to the line named.
  g = guide_along({3, 4, 20}, down, entry, target);
  EXPECT_NEAR(g.lateral_mm, 5, 1e-12);
  EXPECT_NEAR(g.depth_to_target_mm, 20, 1e-12);
  EXPECT_LT((g.tip_to_line - Eigen::Vector3d(-3, -4, 0)).norm(), 1e-12);
  EXPECT_NEAR(g.distance_to_target_mm, std::sqrt(9.0 + 16.0 + 400.0), 1e-12);
  // Past the target, pointing backwards, tilted 90 degrees.
  EXPECT_NEAR(guide_along({0, 0, -7}, down, entry, target).depth_to_target_mm, -7, 1e-12);
  EXPECT_NEAR(guide_along({0, 0, 10}, -down, entry, target).angle_rad, M_PI, 1e-9);
  EXPECT_NEAR(guide_along({0, 0, 10}, {1, 0, 0}, entry, target).angle_rad, M_PI / 2, 1e-12);
  // No path: nothing but the distance.
  g = guide_along({1, 0, 0}, down, target, target);
  EXPECT_NEAR(g.distance_to_target_mm, 1, 1e-12);
  EXPECT_EQ(g.lateral_mm, 0);
}

}  // namespace
}  // namespace ignav::navigation
