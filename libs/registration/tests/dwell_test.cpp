// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/dwell.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include <gtest/gtest.h>

namespace ignav::registration {
namespace {

using namespace std::chrono_literals;

// The online detector, as the fiducial touches and the keyboard use it.
TEST(HoldDetector, FiresOncePerHoldAndAgainAfterLeaving) {
  HoldDetector trigger;
  auto t = Clock::time_point{} + 10s;
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 0.1);
  int fired = 0;
  std::optional<Hold> first;
  const auto feed = [&](const Eigen::Vector3d& p, double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * 120); ++i) {
      if (auto c = trigger.add(p + Eigen::Vector3d(g(rng), g(rng), g(rng)), t)) {
        ++fired;
        if (!first) first = c;
      }
      t += std::chrono::microseconds(8333);
    }
  };
  feed(Eigen::Vector3d(10, 20, 30), 0.9);
  EXPECT_EQ(fired, 0);
  EXPECT_GT(trigger.progress(), 0.8);
  feed(Eigen::Vector3d(10, 20, 30), 3.0);  // held on: one capture, not three
  EXPECT_EQ(fired, 1);
  ASSERT_TRUE(first);
  EXPECT_LT((first->mean - Eigen::Vector3d(10, 20, 30)).norm(), 0.05);
  EXPECT_NEAR(first->rms_spread_mm, 0.1 * std::sqrt(3.0), 0.03);
  EXPECT_EQ(trigger.progress(), 0.0);
  feed(Eigen::Vector3d(13, 20, 30), 2.0);  // 3 mm away: still the same touch
  EXPECT_EQ(fired, 1);
  feed(Eigen::Vector3d(30, 20, 30), 1.5);  // elsewhere: a new touch
  EXPECT_EQ(fired, 2);
}

TEST(HoldDetector, APointerHiddenForLongerThanTheGapOrANanRestartsTheHold) {
  HoldDetector trigger;
  auto t = Clock::time_point{} + 10s;
  const Eigen::Vector3d p(1, 2, 3);
  for (int i = 0; i < 80; ++i, t += 10ms) EXPECT_FALSE(trigger.add(p, t));
  for (int i = 0; i < 50; ++i, t += 10ms) trigger.unseen(t);  // the tracker's frames, without the pointer, for half a second
  for (int i = 0; i < 80; ++i, t += 10ms) EXPECT_FALSE(trigger.add(p, t)) << i;
  EXPECT_FALSE(trigger.add(Eigen::Vector3d(NAN, 0, 0), t));
  for (int i = 0; i < 80; ++i, t += 10ms) EXPECT_FALSE(trigger.add(p, t));
  for (int i = 0; i < 40 && !trigger.add(p, t); ++i) t += 10ms;
  EXPECT_EQ(trigger.progress(), 0.0) << "it fired after a whole second of samples";
}

TEST(HoldDetector, AMissedFrameOrASlowTrackerKeepsTheHold) {
  const Eigen::Vector3d p(1, 2, 3);
  {
    // One frame in the middle of the hold without the pointer: 0.8 s + 0.2 s still fire.
    HoldDetector trigger;
    auto t = Clock::time_point{} + 10s;
    for (int i = 0; i < 80; ++i, t += 10ms) EXPECT_FALSE(trigger.add(p, t));
    trigger.unseen(t);
    t += 10ms;
    bool fired = false;
    for (int i = 0; i < 25 && !fired; ++i, t += 10ms) fired = trigger.add(p, t).has_value();
    EXPECT_TRUE(fired) << "a single missed frame restarted the hold";
  }
  {
    // A loaded machine's camera: a frame every 0.4 s, each seeing the pointer. The hold completes
    // on the fourth (1.2 s after the first).
    HoldDetector trigger;
    auto t = Clock::time_point{} + 10s;
    int fired_at = -1;
    for (int i = 0; i < 6 && fired_at < 0; ++i, t += 400ms)
      if (trigger.add(p, t)) fired_at = i;
    EXPECT_EQ(fired_at, 3);
  }
  {
    // But a tracker silent for longer than max_silence starts the hold again.
    HoldDetector trigger;
    auto t = Clock::time_point{} + 10s;
    for (int i = 0; i < 80; ++i, t += 10ms) EXPECT_FALSE(trigger.add(p, t));
    t += 2500ms;
    for (int i = 0; i < 80; ++i, t += 10ms) EXPECT_FALSE(trigger.add(p, t)) << i;
  }
}

TEST(HoldDetector, ALoadedTrackersFewFramesCaptureTheHoldNotTheApproach) {
  // The tip comes down onto the point as the demo's pointer does (an arc 20 mm high over 2.5 s),
  // then holds there; the camera sees it every 300, 150 or 33 ms. The capture is the hold.
  const Eigen::Vector3d p(1, 2, 3);
  for (const auto gap : {300ms, 150ms, 33ms}) {
    HoldDetector trigger;
    auto t = Clock::time_point{} + 10s;
    std::optional<Hold> c;
    const int arriving = static_cast<int>(2.5s / gap);
    for (int k = arriving; k > 0; --k, t += gap) {
      const double u = 1.0 - std::chrono::duration<double>(k * gap).count() / 2.5;
      c = trigger.add(p + Eigen::Vector3d(0, 0, 20 * std::sin(std::numbers::pi * u)), t);
      ASSERT_FALSE(c) << "captured in the air, " << k << " frames before landing";
    }
    for (int i = 0; i < 100 && !c; ++i, t += gap) c = trigger.add(p, t);
    ASSERT_TRUE(c) << "never captured at " << gap.count() << " ms a frame";
    EXPECT_LT((c->mean - p).norm(), 0.2) << gap.count() << " ms a frame: captured " << c->mean.transpose() << " from " << c->samples << " samples";
  }
}

TEST(HoldDetector, AFrameOfTheTipLeavingIsNotPartOfTheHold) {
  // A loaded machine's camera, a frame every 0.5 s: the tip held still for 0.5 s (two frames), then
  // seen already 9 mm on its way (the demo's pointer lifts off at 25 mm/s). That is not a 1 s hold,
  // and nothing may be captured with the leaving frames in it: a moving average over 8 frames made
  // them look still, and the capture came out 11 mm off.
  const Eigen::Vector3d p(1, 2, 3);
  HoldDetector trigger;
  auto t = Clock::time_point{} + 10s;
  for (const double off : {30.0, 15.0, 0.0, 0.0, 9.0, 25.0, 45.0}) {
    const auto c = trigger.add(p + Eigen::Vector3d(off, 0, 0), t);
    EXPECT_FALSE(c) << "captured " << (c->mean - p).norm() << " mm off, at the frame " << off << " mm away";
    t += 500ms;
  }
}

TEST(HoldDetector, AClockThatGoesBackStartsTheAverageAgain) {
  // A replay that starts over: the samples' times jump back by a minute. The hold starts again at
  // the new times (the earlier samples, stamped later, would otherwise never be shed), and fires.
  HoldDetector trigger;
  auto t = Clock::time_point{} + 70s;
  const Eigen::Vector3d far(40, 0, 0), p(1, 2, 3);
  for (int i = 0; i < 100; ++i, t += 10ms) EXPECT_FALSE(trigger.add(far, t));
  t -= 60s;
  bool fired = false;
  for (int i = 0; i < 150 && !fired; ++i, t += 10ms) fired = trigger.add(p, t).has_value();
  EXPECT_TRUE(fired) << "a hold after the clock went back never fired";
  // The same when the tip rests at one place across the jump: the hold restarts at the new times.
  HoldDetector still;
  t = Clock::time_point{} + 70s;
  for (int i = 0; i < 50; ++i, t += 10ms) EXPECT_FALSE(still.add(p, t));
  t -= 60s;
  fired = false;
  for (int i = 0; i < 150 && !fired; ++i, t += 10ms) fired = still.add(p, t).has_value();
  EXPECT_TRUE(fired) << "a tip resting across the jump never fired";
}


// Offline, over a recording.

TEST(Dwell, FindsEachHoldInOrderAndAveragesIt) {
  // 60 Hz: hold 2 s at each of three points (0.2 mm tremor), moving 1 s between them.
  const std::vector<Eigen::Vector3d> holds{{0, 0, 0}, {40, 10, 5}, {-20, 50, 0}};
  std::mt19937 rng(2);
  std::normal_distribution<double> tremor(0.0, 0.2);
  std::vector<Eigen::Vector3d> tip;
  std::vector<double> t;
  double now = 0;
  for (std::size_t h = 0; h < holds.size(); ++h) {
    for (int i = 0; i < 120; ++i, now += 1.0 / 60) {
      tip.push_back(holds[h] + Eigen::Vector3d(tremor(rng), tremor(rng), tremor(rng)));
      t.push_back(now);
    }
    if (h + 1 == holds.size()) break;
    for (int i = 1; i < 60; ++i, now += 1.0 / 60) {
      tip.push_back(holds[h] + (holds[h + 1] - holds[h]) * (i / 60.0));
      t.push_back(now);
    }
  }
  const auto dwells = find_dwells(tip, t);
  ASSERT_TRUE(dwells) << dwells.error().message;
  ASSERT_EQ(dwells->size(), 3u);
  for (std::size_t h = 0; h < 3; ++h) {
    EXPECT_LT(((*dwells)[h].mean_mm - holds[h]).norm(), 0.15) << h;
    EXPECT_GT((*dwells)[h].end_s - (*dwells)[h].start_s, 1.8);
    EXPECT_NEAR((*dwells)[h].rms_spread_mm, 0.2 * std::sqrt(3.0), 0.1);
  }
  EXPECT_LT((*dwells)[0].end_s, (*dwells)[1].start_s);
}

TEST(Dwell, AnOddNoisyPoseDoesNotSplitADwell) {
  std::vector<Eigen::Vector3d> tip(180, Eigen::Vector3d(5, 5, 5));
  std::vector<double> t;
  for (int i = 0; i < 180; ++i) t.push_back(i / 60.0);
  for (int i : {40, 90, 91, 150}) tip[static_cast<std::size_t>(i)] += Eigen::Vector3d(0, 0, 6);  // glitches, 6 mm off
  const auto dwells = find_dwells(tip, t);
  ASSERT_TRUE(dwells);
  ASSERT_EQ(dwells->size(), 1u);
  EXPECT_LT(((*dwells)[0].mean_mm - Eigen::Vector3d(5, 5, 5)).norm(), 1e-9);  // the glitches are not averaged in
  EXPECT_EQ((*dwells)[0].samples, 176u);
}

TEST(Dwell, ASlowDriftIsNotADwellAndBadInputIsRefused) {
  std::vector<Eigen::Vector3d> tip;
  std::vector<double> t;
  for (int i = 0; i < 600; ++i) {
    tip.emplace_back(i * 0.1, 0, 0);  // 6 mm/s
    t.push_back(i / 60.0);
  }
  const auto none = find_dwells(tip, t);
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
  t[10] = 0;
  EXPECT_NE(find_dwells(tip, t).error().message.find("go back"), std::string::npos);
  EXPECT_FALSE(find_dwells(tip, std::span(t).first(5)));
  EXPECT_FALSE(find_dwells(tip, t, HoldOptions{.radius_mm = 0.0}));
  EXPECT_FALSE(find_dwells(tip, t, HoldOptions{.hold = std::chrono::duration<double>(0.0)}));
}

}  // namespace
}  // namespace ignav::registration
