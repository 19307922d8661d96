// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <optional>
#include <filesystem>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_tracker_source.hpp"
#include "ignav/tracking/replay_tracker.hpp"

namespace ignav::tracking {
namespace {

using std::chrono::milliseconds;

std::vector<TrackingFrame> script(std::size_t n) {
  std::vector<TrackingFrame> frames;
  for (std::size_t i = 0; i < n; ++i) {
    TrackingFrame f;
    f.stamp = Clock::time_point(std::chrono::milliseconds(10 * i));
    Rigid3 T = Rigid3::Identity();
    T.translation() = Eigen::Vector3d(static_cast<double>(i), 0, 1000);
    f.tools.push_back(ToolPose{FrameId{"Stylus"}, T, ToolStatus::ok, 0.1});
    frames.push_back(f);
  }
  return frames;
}

TEST(TrackerLifecycle, RequestsThatDoNotFitTheStateAreRefusedWithTheReason) {
  ScriptedTracker tracker({FrameId{"Stylus"}}, script(3));
  EXPECT_EQ(tracker.state(), TrackerState::disconnected);
  const auto early = tracker.next_frame(milliseconds(10));
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, Errc::device);
  EXPECT_NE(early.error().message.find("it is disconnected; call connect() first"), std::string::npos) << early.error().message;
  EXPECT_FALSE(tracker.start_tracking());
  EXPECT_FALSE(tracker.stop_tracking());

  ASSERT_TRUE(tracker.connect());
  EXPECT_EQ(tracker.state(), TrackerState::connected);
  EXPECT_FALSE(tracker.connect());  // already connected
  const auto not_started = tracker.next_frame(milliseconds(10));
  ASSERT_FALSE(not_started);
  EXPECT_NE(not_started.error().message.find("call start_tracking() first"), std::string::npos);

  ASSERT_TRUE(tracker.start_tracking());
  EXPECT_EQ(tracker.state(), TrackerState::tracking);
  EXPECT_FALSE(tracker.start_tracking());
  ASSERT_TRUE(tracker.next_frame(milliseconds(10)));
  ASSERT_TRUE(tracker.stop_tracking());
  EXPECT_EQ(tracker.state(), TrackerState::connected);
  tracker.disconnect();
  EXPECT_EQ(tracker.state(), TrackerState::disconnected);
}

TEST(TrackerLifecycle, EndOfStreamIsACleanFaultUntilReconnect) {
  ScriptedTracker tracker({FrameId{"Stylus"}}, script(2));
  ASSERT_TRUE(tracker.connect());
  ASSERT_TRUE(tracker.start_tracking());
  ASSERT_TRUE(tracker.next_frame(milliseconds(0)));
  ASSERT_TRUE(tracker.next_frame(milliseconds(0)));
  const auto end = tracker.next_frame(milliseconds(0));
  ASSERT_FALSE(end);
  EXPECT_NE(end.error().message.find("end of stream"), std::string::npos);
  EXPECT_EQ(tracker.state(), TrackerState::fault);
  ASSERT_TRUE(tracker.fault());
  // Every later request gets the same error at once.
  for (int i = 0; i < 3; ++i) EXPECT_EQ(tracker.next_frame(milliseconds(1000)).error().message, end.error().message);
  EXPECT_FALSE(tracker.stop_tracking());
  ASSERT_TRUE(tracker.connect());  // recovery
  ASSERT_TRUE(tracker.start_tracking());
  const auto again = tracker.next_frame(milliseconds(0));
  ASSERT_TRUE(again);
  EXPECT_EQ(again->tools[0].T_tracker_tool.translation().x(), 0.0);
}

io::Sequence recording() {
  io::Sequence s;
  for (int i = 0; i < 5; ++i) {
    io::SequenceFrame f;
    f.timestamp_s = 100.0 + 0.05 * i;
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T(0, 3) = i;
    f.transforms["StylusToTracker"] = io::SequenceTransform{T, i == 2 ? ToolStatus::missing : ToolStatus::ok};
    f.transforms["ReferenceToTracker"] = io::SequenceTransform{Eigen::Matrix4d::Identity(), ToolStatus::ok};
    f.transforms["StylusToReference"] = io::SequenceTransform{T, ToolStatus::ok};
    if (i == 4) f.transforms["StylusToTracker"].T(0, 0) = 3.0;  // corrupt: not rigid
    s.frames.push_back(f);
  }
  return s;
}

TEST(ReplayTracker, PlaysARecordingBackWithStatusesAndTimes) {
  auto tracker = ReplayTracker::create(recording());
  ASSERT_TRUE(tracker) << tracker.error().message;
  const auto tools = (*tracker)->tools();
  ASSERT_EQ(tools.size(), 2u);
  EXPECT_EQ(tools[0].name, "Reference");
  EXPECT_EQ(tools[1].name, "Stylus");
  ASSERT_TRUE((*tracker)->connect());
  ASSERT_TRUE((*tracker)->start_tracking());
  std::vector<TrackingFrame> frames;
  for (int i = 0; i < 5; ++i) {
    auto f = (*tracker)->next_frame(milliseconds(0));
    ASSERT_TRUE(f) << f.error().message;
    frames.push_back(*f);
  }
  EXPECT_NEAR(std::chrono::duration<double>(frames[4].stamp - frames[0].stamp).count(), 0.2, 1e-9);
  EXPECT_EQ(frames[1].tools[1].T_tracker_tool.translation().x(), 1.0);
  EXPECT_EQ(frames[2].tools[1].status, ToolStatus::missing);
  EXPECT_EQ(frames[4].tools[1].status, ToolStatus::invalid);  // a non-rigid matrix never passes as a pose
  const auto end = (*tracker)->next_frame(milliseconds(0));
  ASSERT_FALSE(end);
  EXPECT_NE(end.error().message.find("all 5 frames"), std::string::npos);
  EXPECT_EQ((*tracker)->state(), TrackerState::fault);
}

TEST(ReplayTracker, RefusesRecordingsWithoutTrackerTransforms) {
  io::Sequence s;
  io::SequenceFrame f;
  f.transforms["StylusToReference"] = {};
  s.frames.push_back(f);
  const auto r = ReplayTracker::create(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("it holds: StylusToReference"), std::string::npos) << r.error().message;
  ReplayOptions reference;
  reference.tracker = FrameId{"Reference"};
  EXPECT_TRUE(ReplayTracker::create(s, reference));
  EXPECT_EQ(ReplayTracker::open("/no/such/file.igs.mha").error().code, Errc::not_found);
}

// The truth served is the frame's own: with no FLE the measured pose is the truth exactly, on a
// moving tool, so a truth from the frame before or after is caught.
TEST(SimulatedTrackerSource, ServesTheSimulatedTrackerWithItsTruth) {
  sim::SimulatedTrackerOptions options;
  options.rate_hz = 100;
  options.fle = sim::FleModel::isotropic(0.0);
  sim::FreeMotionOptions motion;
  motion.centre.translation() = Eigen::Vector3d(0, 0, 1000);
  motion.duration_s = 1.0;
  sim::SimulatedTrackerSource source({sim::SimulatedTool{FrameId{"Reference"}, {{0, 0, 0}, {50, 0, 0}, {0, 40, 0}}, sim::free_motion(motion)}},
                                options, sim::SimulatedSourceOptions{.realtime = false, .end_after_s = 0.5});
  EXPECT_FALSE(source.next_frame(milliseconds(0)));
  ASSERT_TRUE(source.connect());
  ASSERT_TRUE(source.start_tracking());
  int frames = 0;
  double smallest_step_mm = 1e9;
  std::optional<Rigid3> previous;
  for (;;) {
    auto f = source.next_frame(milliseconds(0));
    if (!f) {
      EXPECT_NE(f.error().message.find("end of stream"), std::string::npos);
      break;
    }
    ++frames;
    ASSERT_TRUE(source.last_truth());
    const Rigid3& truth = source.last_truth()->T_tracker_tool_true[0];
    EXPECT_LT(translation_distance_mm(f->tools[0].T_tracker_tool, truth), 1e-6) << "frame " << frames;
    EXPECT_LT(rotation_angle_rad(f->tools[0].T_tracker_tool, truth), 1e-9) << "frame " << frames;
    if (previous) smallest_step_mm = std::min(smallest_step_mm, translation_distance_mm(*previous, truth));
    previous = truth;
  }
  EXPECT_EQ(frames, 51);  // t = 0 .. 0.5 s at 100 Hz
  EXPECT_GT(smallest_step_mm, 0.01) << "the tool moves between frames, so an off-by-one truth would differ";
  EXPECT_EQ(source.state(), TrackerState::fault);
}

// With the default FLE (0.1, 0.1, 0.25 mm), the pose of a 3-marker tool at 1 m is off its truth
// by what the fit makes of that. Seeds 1-10, 51 frames each: the mean error at its origin marker
// is 0.22-0.26 mm per seed and 0.236 mm pooled, the worst frame 0.45-0.91 mm. The pooled mean's
// bounds catch an FLE left out, applied twice or scaled by the wrong axis.
TEST(SimulatedTrackerSource, ItsNoiseIsTheFleModelsThroughTheFit) {
  double worst_mm = 0;
  double sum_mm = 0;
  int frames = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    sim::SimulatedTrackerOptions options;
    options.rate_hz = 100;
    options.seed = seed;
    Rigid3 T = Rigid3::Identity();
    T.translation() = Eigen::Vector3d(0, 0, 1000);
    sim::SimulatedTrackerSource source({sim::SimulatedTool{FrameId{"Reference"}, {{0, 0, 0}, {50, 0, 0}, {0, 40, 0}}, sim::static_motion(T, 1)}},
                                  options, sim::SimulatedSourceOptions{.realtime = false, .end_after_s = 0.5});
    ASSERT_TRUE(source.connect());
    ASSERT_TRUE(source.start_tracking());
    for (auto f = source.next_frame(milliseconds(0)); f; f = source.next_frame(milliseconds(0)), ++frames) {
      const double e = translation_distance_mm(f->tools[0].T_tracker_tool, source.last_truth()->T_tracker_tool_true[0]);
      worst_mm = std::max(worst_mm, e);
      sum_mm += e;
    }
  }
  ASSERT_EQ(frames, 510);
  EXPECT_GT(sum_mm / frames, 0.20);
  EXPECT_LT(sum_mm / frames, 0.28);
  EXPECT_LT(worst_mm, 1.2);
}

}  // namespace
}  // namespace ignav::tracking
