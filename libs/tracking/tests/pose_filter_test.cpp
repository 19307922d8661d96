// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/pose_filter.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::tracking {
namespace {

Clock::time_point at(double t_s) { return Clock::time_point{} + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t_s)); }

TEST(PoseFilter, CalmsAStillToolsJitter) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.3);  // mm and mrad-ish jitter of a webcam pose
  PoseFilter filter;
  double raw_sq = 0, filtered_sq = 0;
  for (int i = 0; i < 600; ++i) {
    Rigid3 T = Rigid3::Identity();
    T.translation() = Eigen::Vector3d(n(rng), n(rng), 400 + n(rng));
    T.linear() = so3_exp(Eigen::Vector3d(n(rng), n(rng), n(rng)) * 1e-3);
    const Rigid3 F = filter.update(T, at(i / 30.0));
    if (i < 60) continue;  // settling
    raw_sq += (T.translation() - Eigen::Vector3d(0, 0, 400)).squaredNorm();
    filtered_sq += (F.translation() - Eigen::Vector3d(0, 0, 400)).squaredNorm();
  }
  EXPECT_LT(std::sqrt(filtered_sq / raw_sq), 0.35);
}

TEST(PoseFilter, LagMatchesTheSmootherAtItsCutoff) {
  // A tool moving steadily: after settling, the filtered pose trails the true one by v * lag.
  const OneEuroOptions options;
  for (double speed : {20.0, 100.0, 300.0}) {
    PoseFilter filter(options);
    Rigid3 last = Rigid3::Identity();
    const double rate = 60.0;
    for (int i = 0; i < 600; ++i) {
      Rigid3 T = Rigid3::Identity();
      T.translation() = Eigen::Vector3d(speed * i / rate, 0, 400);
      last = filter.update(T, at(i / rate));
    }
    const double trail_mm = speed * 599 / rate - last.translation().x();
    const double lag = trail_mm / speed;
    EXPECT_NEAR(lag, filter_lag_s(options, speed), 0.05 * filter_lag_s(options, speed)) << speed << " mm/s";
  }
}

TEST(PoseFilter, RotationFollowsTheGeodesic) {
  PoseFilter filter;
  Rigid3 last = Rigid3::Identity();
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2).normalized();
  for (int i = 0; i < 300; ++i) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(axis * (0.2 * i / 30.0));  // 0.2 rad/s about a fixed axis
    last = filter.update(T, at(i / 30.0));
  }
  // The filtered rotation lies on the same axis, behind the true one.
  const Eigen::Vector3d w = so3_log(last.linear());
  EXPECT_LT((w.normalized() - axis).norm(), 1e-6);
  // Behind by the smoother's lag at its cutoff (1 + 3 * 0.2 Hz): 0.1 s, 0.02 rad.
  const OneEuroOptions o;
  const double lag = 1.0 / (2 * 3.14159265358979 * (o.min_cutoff_hz + o.beta_per_rad * 0.2));
  EXPECT_NEAR(0.2 * 299 / 30.0 - w.norm(), 0.2 * lag, 0.1 * 0.2 * lag);
}

// A pointer pivoting in a divot, its frames coming at uneven times (a loaded machine drops some):
// the filtered poses lag the true ones, yet keep the tip in the divot, so a pivot calibration on
// them is not biased. Filtering translation and rotation each with its own cutoff put the tip
// millimetres off.
TEST(PoseFilter, APointerPivotingInADivotKeepsItsTipThere) {
  const Eigen::Vector3d p_tool_tip(0, 0, -150);
  const Eigen::Vector3d p_tracker_divot(20, -30, 480);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> gap(0.01, 0.3);
  PoseFilter filter;
  double t = 0, max_tip_off_mm = 0, max_lag_rad = 0;
  for (int i = 0; i < 300; ++i) {
    t += gap(rng);
    // A cone about the tracker's z, 25 degrees wide, swept faster and slower.
    const double phase = 2.0 * t + 0.8 * std::sin(1.3 * t);
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0, 0, phase)) * so3_exp(Eigen::Vector3d(0.44, 0, 0)) * so3_exp(Eigen::Vector3d(0, 0, -phase));
    T.translation() = p_tracker_divot - T.linear() * p_tool_tip;
    const Rigid3 F = filter.update(T, at(t));
    max_tip_off_mm = std::max(max_tip_off_mm, (F * p_tool_tip - p_tracker_divot).norm());
    max_lag_rad = std::max(max_lag_rad, rotation_angle_rad(F, T));
  }
  EXPECT_LT(max_tip_off_mm, 1e-6);
  EXPECT_GT(max_lag_rad, 0.05) << "the filter smooths: its poses are not the raw ones";
}

TEST(PoseFilter, ResetAndOutOfOrderStampsPassThrough) {
  PoseFilter filter;
  Rigid3 a = Rigid3::Identity(), b = Rigid3::Identity();
  b.translation() = Eigen::Vector3d(100, 0, 0);
  filter.update(a, at(0.0));
  EXPECT_LT(filter.update(b, at(0.1)).translation().x(), 100.0);  // smoothed
  filter.reset();
  EXPECT_DOUBLE_EQ(filter.update(a, at(0.2)).translation().x(), 0.0);  // after a reset: the pose itself
  EXPECT_DOUBLE_EQ(filter.update(b, at(0.2)).translation().x(), 100.0);  // same stamp: no dt, pass through
}

TEST(PoseFilter, BadOptionsAreRefused) {
  OneEuroOptions o;
  o.min_cutoff_hz = 0;
  EXPECT_FALSE(validate(o));
  o = {};
  o.beta_per_mm = std::nan("");
  EXPECT_FALSE(validate(o));
  EXPECT_TRUE(validate(OneEuroOptions{}));
}

}  // namespace
}  // namespace ignav::tracking
