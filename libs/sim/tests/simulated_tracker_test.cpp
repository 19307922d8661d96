// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_tracker.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {
namespace {

constexpr unsigned kSeed = 20261214;

// Four marker spheres, as on a passive optical tool (mm, tool frame).
const std::vector<Eigen::Vector3d> kMarkers{{0, 0, 0}, {0, 50, 0}, {40, 80, 0}, {-30, 110, 10}};

SimulatedTool tool(std::string name, std::shared_ptr<const Motion> motion) {
  return SimulatedTool{FrameId{std::move(name)}, kMarkers, std::move(motion)};
}

TEST(Motions, PivotKeepsTheTipOnThePivot) {
  PivotMotionOptions o;
  o.p_tracker_pivot = Eigen::Vector3d(10, -20, -900);
  o.p_tool_tip = Eigen::Vector3d(5, -3, -160);
  const auto motion = pivot_motion(o);
  double span = 0;
  const Rigid3 first = motion->T_tracker_tool(0);
  for (double t = 0; t <= o.duration_s; t += 0.05) {
    const Rigid3 T = motion->T_tracker_tool(t);
    EXPECT_LT((T * o.p_tool_tip - o.p_tracker_pivot).norm(), 1e-9);
    span = std::max(span, rotation_angle_rad(first, T));
  }
  EXPECT_GT(span, 0.6);  // a pivot calibration needs a wide cone
}

TEST(Motions, TraceFollowsThePathAndDwellHoldsStill) {
  TraceMotionOptions trace;
  trace.path_tracker = {{0, 0, -1000}, {50, 0, -1000}, {50, 30, -990}};
  trace.p_tool_tip = Eigen::Vector3d(0, 0, -140);
  const auto motion = trace_motion(trace);
  ASSERT_TRUE(motion);
  EXPECT_NEAR((*motion)->duration_s(), (50.0 + std::hypot(30.0, 10.0)) / 20.0, 1e-12);
  const Eigen::Vector3d mid = (*motion)->T_tracker_tool(1.25) * trace.p_tool_tip;  // 25 mm along
  EXPECT_LT((mid - Eigen::Vector3d(25, 0, -1000)).norm(), 1e-9);

  DwellMotionOptions dwell;
  dwell.points_tracker = {{0, 0, -1000}, {30, 40, -1000}};
  dwell.p_tool_tip = Eigen::Vector3d(0, 0, -140);
  dwell.tremor_mm = 0.15;
  const auto d = dwell_motion(dwell);
  ASSERT_TRUE(d);
  EXPECT_NEAR((*d)->duration_s(), 2 * 2.0 + 1.5, 1e-12);
  double worst = 0;
  for (double t = 0; t < 2.0; t += 0.01) {
    worst = std::max(worst, ((*d)->T_tracker_tool(t) * dwell.p_tool_tip - dwell.points_tracker[0]).norm());
  }
  EXPECT_LT(worst, 4 * 0.15);
  EXPECT_GT(worst, 0.05);  // a real hand trembles
  EXPECT_LT(((*d)->T_tracker_tool(4.5) * dwell.p_tool_tip - dwell.points_tracker[1]).norm(), 4 * 0.15);

  EXPECT_FALSE(trace_motion(TraceMotionOptions{}));
  EXPECT_FALSE(dwell_motion(DwellMotionOptions{}));
}

TEST(SimulatedTracker, FleGivesTheExpectedFitResidualAndPoseError) {
  // sigma = 0.25 mm per axis on each of N = 4 markers: the rigid fit leaves 3N - 6 degrees of freedom,
  // so E[rms^2] = sigma^2 (3N - 6) / N, and the centroid is off by sigma / sqrt(N) per axis.
  const double sigma = 0.25;
  FreeMotionOptions free;
  free.centre.translation() = Eigen::Vector3d(0, 0, -1200);
  free.seed = kSeed;
  SimulatedTrackerOptions o;
  o.fle = FleModel::isotropic(sigma);
  o.seed = kSeed;
  auto tracker = SimulatedTracker::create({tool("Stylus", free_motion(free))}, o);
  ASSERT_TRUE(tracker) << tracker.error().message;
  const Eigen::Vector3d centroid = (kMarkers[0] + kMarkers[1] + kMarkers[2] + kMarkers[3]) / 4.0;
  double rms2 = 0, centroid2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const SimulatedFrame f = tracker->next();
    ASSERT_EQ(f.measured.tools[0].status, ToolStatus::ok);
    rms2 += std::pow(f.measured.tools[0].quality_rms_mm, 2);
    centroid2 += (f.measured.tools[0].T_tracker_tool * centroid - f.T_tracker_tool_true[0] * centroid).squaredNorm();
  }
  // Tolerances from a sweep of 20 seeds at n = 4000: both statistics within 4% of theory.
  EXPECT_NEAR(std::sqrt(rms2 / n), sigma * std::sqrt((3.0 * 4 - 6) / 4), 0.06 * sigma);
  EXPECT_NEAR(std::sqrt(centroid2 / n / 3.0), sigma / 2.0, 0.06 * sigma / 2.0);
}

TEST(SimulatedTracker, DropoutsComeInBurstsAtTheConfiguredRate) {
  SimulatedTrackerOptions o;
  o.dropout_probability = 0.02;
  o.dropout_mean_frames = 5.0;
  o.seed = kSeed;
  auto tracker = SimulatedTracker::create({tool("Reference", static_motion(Rigid3::Identity(), 10.0))}, o);
  ASSERT_TRUE(tracker);
  int missing = 0, bursts = 0;
  bool previous = false;
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    const bool gone = tracker->next().measured.tools[0].status == ToolStatus::missing;
    missing += gone;
    bursts += gone && !previous;
    previous = gone;
  }
  // A burst starts with p = 0.02 per visible frame and lasts 1 + Geometric(1/5) frames (mean ~5):
  // missing fraction ~ p L / (1 + p L) with L the mean length.
  const double mean_length = static_cast<double>(missing) / bursts;
  EXPECT_NEAR(mean_length, 5.0, 0.5);
  const double expected = 0.02 * mean_length / (1 + 0.02 * mean_length);
  EXPECT_NEAR(static_cast<double>(missing) / n, expected, 0.01);
}

TEST(SimulatedTracker, WorkingVolumeLatencyAndJitter) {
  SimulatedTrackerOptions o;
  o.rate_hz = 50;
  o.working_volume = WorkingVolume{};
  o.latency = std::chrono::milliseconds(30);
  o.jitter = std::chrono::microseconds(500);
  o.seed = kSeed;
  Rigid3 near = Rigid3::Identity();
  near.translation() = Eigen::Vector3d(0, 0, 1000);
  Rigid3 behind = Rigid3::Identity();
  behind.translation() = Eigen::Vector3d(0, 0, 200);  // closer than the 500 mm near limit
  const auto start = Clock::time_point(std::chrono::seconds(100));
  auto tracker = SimulatedTracker::create({tool("In", static_motion(near, 1)), tool("Out", static_motion(behind, 1))}, o, start);
  ASSERT_TRUE(tracker);
  double previous = -1;
  double first = 0, last = 0;
  const int n = 500;
  for (int i = 0; i < n; ++i) {
    const SimulatedFrame f = tracker->next();
    EXPECT_EQ(f.measured.tools[0].status, ToolStatus::ok);
    EXPECT_EQ(f.measured.tools[1].status, ToolStatus::out_of_view);
    EXPECT_GT(f.t_measured_s, previous);
    EXPECT_NEAR(f.t_emitted_s - f.t_measured_s, 0.030, 1e-12);
    EXPECT_NEAR(std::chrono::duration<double>(f.measured.stamp - start).count(), f.t_measured_s, 1e-6);
    previous = f.t_measured_s;
    if (i == 0) first = f.t_measured_s;
    last = f.t_measured_s;
  }
  EXPECT_NEAR((last - first) / (n - 1), 1.0 / 50, 1e-5);
}

TEST(SimulatedTracker, RefusesBadConfigurations) {
  EXPECT_FALSE(SimulatedTracker::create({}, {}));
  SimulatedTool two{FrameId{"T"}, {{0, 0, 0}, {1, 0, 0}}, static_motion(Rigid3::Identity(), 1)};
  EXPECT_NE(SimulatedTracker::create({two}, {}).error().message.find("at least 3"), std::string::npos);
  SimulatedTool line{FrameId{"T"}, {{0, 0, 0}, {10, 0, 0}, {20, 0, 0}}, static_motion(Rigid3::Identity(), 1)};
  EXPECT_NE(SimulatedTracker::create({line}, {}).error().message.find("collinear"), std::string::npos);
  SimulatedTool no_motion{FrameId{"T"}, kMarkers, nullptr};
  EXPECT_FALSE(SimulatedTracker::create({no_motion}, {}));
  SimulatedTrackerOptions bad;
  bad.rate_hz = 0;
  EXPECT_FALSE(SimulatedTracker::create({tool("T", static_motion(Rigid3::Identity(), 1))}, bad));
  bad = {};
  bad.dropout_probability = 1.5;
  EXPECT_FALSE(SimulatedTracker::create({tool("T", static_motion(Rigid3::Identity(), 1))}, bad));
  bad = {};
  bad.fle.sigma_mm.x() = -1;
  EXPECT_FALSE(SimulatedTracker::create({tool("T", static_motion(Rigid3::Identity(), 1))}, bad));
}

}  // namespace
}  // namespace ignav::sim
