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
  feed(std::nullopt, 1s);  // not seen, and seen again where it rested
  EXPECT_FALSE(kb->state().touching) << "a hidden tip is on no key";
  feed(Eigen::Vector3d(-38, 1, 0), 2s);
  EXPECT_EQ(fired.size(), 2u) << "the tip never left the key";
  feed(Eigen::Vector3d(0, 0, 0), 100ms);  // off the key, and back
  feed(Eigen::Vector3d(-38, 1, 0), 700ms);
  EXPECT_EQ(fired.size(), 2u);
  feed(Eigen::Vector3d(-38, 1, 0), 200ms);
  EXPECT_EQ(fired.size(), 3u);
}

// The camera loses the pointer now and then while it rests on a key. A missed frame must neither
// fire the key twice (a second "next fiducial" would skip one) nor throw a hold away; a longer
// absence starts the hold again.
TEST(VirtualKeyboard, DropoutsNeitherRepeatAKeyNorBreakAShortHold) {
  auto kb = VirtualKeyboard::create(keys(), 800ms);
  ASSERT_TRUE(kb);
  auto t = Clock::time_point{} + 5s;
  std::vector<std::pair<std::size_t, Clock::time_point>> fired;
  const Eigen::Vector3d on(41, -2, 1);
  // 100 Hz, every fourth frame without the pointer: the hold runs through them and fires once, on
  // time, and never again while the tip rests there with the same dropouts.
  const auto start = t;
  for (int k = 0; k < 400; ++k, t += 10ms) {
    const bool seen = k % 4 != 3;
    if (auto f = kb->observe(seen ? std::optional(on) : std::nullopt, t)) fired.emplace_back(*f, t);
  }
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0].first, 0u);
  EXPECT_LE(fired[0].second - start, 820ms);
  // Hidden for 1 s and seen again on the key: still the same touch.
  for (auto end = t + 1s; t < end; t += 10ms) kb->observe(std::nullopt, t);
  for (auto end = t + 2s; t < end; t += 10ms)
    if (auto f = kb->observe(on, t)) fired.emplace_back(*f, t);
  EXPECT_EQ(fired.size(), 1u);
  // A new touch hidden for 0.2 s half-way keeps its hold; one hidden for 0.5 s starts again.
  const auto touch = [&](std::chrono::milliseconds hidden) {
    for (auto end = t + 100ms; t < end; t += 10ms) kb->observe(Eigen::Vector3d(0, 0, 0), t);
    const auto begin = t;
    for (auto end = t + 400ms; t < end; t += 10ms) kb->observe(on, t);
    for (auto end = t + hidden; t < end; t += 10ms) kb->observe(std::nullopt, t);
    for (auto end = t + 3s; t < end; t += 10ms)
      if (auto f = kb->observe(on, t)) return t - begin;
    return std::chrono::duration_cast<Clock::duration>(-1s);
  };
  const auto kept = touch(200ms);
  EXPECT_GE(kept, 800ms);
  EXPECT_LE(kept, 810ms) << "the hold counts through a short dropout";
  const auto restarted = touch(500ms);
  EXPECT_GE(restarted, 400ms + 500ms + 800ms) << "a longer absence starts the hold again";
  EXPECT_LE(restarted, 400ms + 500ms + 810ms);
  // A slow tracker (frames 0.4 s apart, none reporting the tip missing) is not a dropout; a tracker
  // silent for 3 s is.
  for (auto end = t + 100ms; t < end; t += 10ms) kb->observe(Eigen::Vector3d(0, 0, 0), t);
  EXPECT_FALSE(kb->observe(on, t));
  t += 400ms;
  EXPECT_FALSE(kb->observe(on, t));
  t += 400ms;
  EXPECT_TRUE(kb->observe(on, t)) << "0.8 s on the key, seen three times";
  for (auto end = t + 100ms; t < end; t += 10ms) kb->observe(Eigen::Vector3d(0, 0, 0), t);
  EXPECT_FALSE(kb->observe(on, t));
  t += 3s;
  EXPECT_FALSE(kb->observe(on, t)) << "a stalled tracker restarts the hold";
  t += 400ms;
  EXPECT_FALSE(kb->observe(on, t));
  t += 400ms;
  EXPECT_TRUE(kb->observe(on, t));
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
