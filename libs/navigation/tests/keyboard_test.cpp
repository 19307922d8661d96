// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/navigation/keyboard.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::navigation {
namespace {

using namespace std::chrono_literals;

std::vector<Hotspot> keys() { return {{"Next", "registration.skip", {40, 0, 0}, 10}, {"View", "view.next", {-40, 0, 0}, 10}}; }

TEST(VirtualKeyboard, AHoldFiresOnceAndLeavingRearms) {
  auto kb = VirtualKeyboard::create(keys(), 800ms);
  ASSERT_TRUE(kb);
  auto t = Clock::time_point{} + 5s;
  std::vector<std::size_t> fired;
  const auto feed = [&](const std::optional<Eigen::Vector3d>& p, std::chrono::milliseconds d) {
    for (auto end = t + d; t < end; t += 10ms)
      if (auto f = kb->observe(p, t)) fired.push_back(*f);
  };
  feed(Eigen::Vector3d(0, 0, 0), 2s);  // between the keys: nothing
  EXPECT_TRUE(fired.empty());
  EXPECT_FALSE(kb->state().touching);
  feed(Eigen::Vector3d(45, 3, 2), 500ms);
  EXPECT_TRUE(fired.empty()) << "too short";
  EXPECT_EQ(kb->state().touching, 0u);
  EXPECT_NEAR(kb->state().progress, 0.61, 0.02);
  feed(Eigen::Vector3d(44, 3, 2), 3s);  // held on: fires once
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], 0u);
  EXPECT_EQ(kb->state().progress, 1.0);
  feed(Eigen::Vector3d(-38, 1, 0), 1s);  // straight to the other key
  ASSERT_EQ(fired.size(), 2u);
  EXPECT_EQ(fired[1], 1u);
  feed(std::nullopt, 1s);  // not seen
  feed(Eigen::Vector3d(-38, 1, 0), 500ms);
  EXPECT_EQ(fired.size(), 2u) << "a gap restarts the hold";
  feed(Eigen::Vector3d(-38, 1, 0), 400ms);
  EXPECT_EQ(fired.size(), 3u);
}

TEST(VirtualKeyboard, TheTipInThePanelFollowsBothTools) {
  Rigid3 T_panel = Rigid3::Identity();
  T_panel.linear() = so3_exp(Eigen::Vector3d(0.3, -0.4, 1.0));
  T_panel.translation() = Eigen::Vector3d(100, 20, 900);
  const Eigen::Vector3d tip(0, -160, 0);
  const Eigen::Vector3d key(40, 0, 0);
  Rigid3 T_pointer = Rigid3::Identity();
  T_pointer.linear() = so3_exp(Eigen::Vector3d(-1.0, 0.2, 0.1));
  T_pointer.translation() = T_panel * key - T_pointer.linear() * tip;
  EXPECT_LT((tip_in_panel(T_panel, T_pointer, tip) - key).norm(), 1e-9);
  // Moving the camera moves both: the tip on the key stays on the key.
  Rigid3 camera = Rigid3::Identity();
  camera.linear() = so3_exp(Eigen::Vector3d(0.5, 0.5, 0));
  camera.translation() = Eigen::Vector3d(-300, 0, 50);
  EXPECT_LT((tip_in_panel(camera * T_panel, camera * T_pointer, tip) - key).norm(), 1e-9);
}

TEST(VirtualKeyboard, BadKeyboards) {
  EXPECT_FALSE(VirtualKeyboard::create({}));
  EXPECT_FALSE(VirtualKeyboard::create(keys(), 0s));
  auto overlapping = keys();
  overlapping[1].p_panel = {25, 0, 0};
  const auto r = VirtualKeyboard::create(overlapping);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("overlap"), std::string::npos);
  auto bad = keys();
  bad[0].radius_mm = -1;
  EXPECT_FALSE(VirtualKeyboard::create(bad));
  bad = keys();
  bad[0].p_panel.x() = NAN;
  EXPECT_FALSE(VirtualKeyboard::create(bad));
}

}  // namespace
}  // namespace ignav::navigation
