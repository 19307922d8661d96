// SPDX-License-Identifier: BSD-3-Clause
// Pivot and axis calibration on synthetic poses with known tip, pivot and axis.
#include "ignav/calibration/pivot.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::calibration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const Eigen::Vector3d kTip(3.0, -2.0, 150.0);
const Eigen::Vector3d kPivot(10.0, 20.0, -300.0);

/// Poses pivoting about kPivot: the tool tilted up to cone_deg from a base orientation, spun freely.
std::vector<Rigid3> pivot_poses(std::size_t n, double cone_deg, std::uint32_t seed, double noise_mm = 0.0, double noise_deg = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Matrix3d base = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0));  // tip pointing down
  std::vector<Rigid3> poses;
  for (std::size_t i = 0; i < n; ++i) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(u(rng), u(rng), 0) * cone_deg * kDeg) * base * so3_exp(Eigen::Vector3d(0, 0, u(rng)));
    T.translation() = kPivot - T.linear() * kTip;
    // Tracker noise on the measured pose.
    T.linear() = T.linear() * so3_exp(Eigen::Vector3d(g(rng), g(rng), g(rng)) * noise_deg * kDeg);
    T.translation() += Eigen::Vector3d(g(rng), g(rng), g(rng)) * noise_mm;
    poses.push_back(T);
  }
  return poses;
}

TEST(Pivot, ExactPosesGiveTheExactTipAndPivotWithEveryMethod) {
  const auto poses = pivot_poses(60, 30, 1);
  for (PivotMethod m : {PivotMethod::least_squares, PivotMethod::sphere, PivotMethod::ransac}) {
    PivotOptions o;
    o.method = m;
    const auto r = calibrate_pivot(poses, o);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_LT((r->p_tool_tip - kTip).norm(), 1e-6) << static_cast<int>(m);
    EXPECT_LT((r->p_tracker_pivot - kPivot).norm(), 1e-6) << static_cast<int>(m);
    EXPECT_LT(r->rms_mm, 1e-6);
    EXPECT_EQ(r->poses_used, 60u);
    EXPECT_GT(r->rotation_span_deg, 40.0);
  }
}

TEST(Pivot, NoisyPosesOverASweepOfSeeds) {
  // 0.25 mm and 0.1 degree of tracker noise, 200 poses in a 30 degree cone: over 20 seeds the tip
  // lands within 0.6 mm (largest seen 0.31 mm) and the RMS estimates the per-pose error.
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const auto poses = pivot_poses(200, 30, seed, 0.25, 0.1);
    const auto lsq = calibrate_pivot(poses);
    ASSERT_TRUE(lsq);
    EXPECT_LT((lsq->p_tool_tip - kTip).norm(), 0.6) << seed;
    EXPECT_LT((lsq->p_tracker_pivot - kPivot).norm(), 0.6) << seed;
    EXPECT_GT(lsq->rms_mm, 0.2);
    EXPECT_LT(lsq->rms_mm, 0.7);
    PivotOptions o;
    o.method = PivotMethod::sphere;
    const auto sphere = calibrate_pivot(poses, o);
    ASSERT_TRUE(sphere);
    EXPECT_LT((sphere->p_tool_tip - kTip).norm(), 1.5) << seed;
  }
}

TEST(Pivot, RansacIgnoresPosesWhereTheTipSlipped) {
  auto poses = pivot_poses(200, 30, 4, 0.2, 0.05);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> slip(5.0, 20.0);
  for (std::size_t i = 0; i < poses.size(); i += 5) poses[i].translation() += Eigen::Vector3d(slip(rng), -slip(rng), slip(rng));
  const auto lsq = calibrate_pivot(poses);
  ASSERT_TRUE(lsq);
  PivotOptions o;
  o.method = PivotMethod::ransac;
  const auto ransac = calibrate_pivot(poses, o);
  ASSERT_TRUE(ransac) << ransac.error().message;
  EXPECT_GT((lsq->p_tool_tip - kTip).norm(), 1.0);  // the slips pull least squares away
  EXPECT_LT((ransac->p_tool_tip - kTip).norm(), 0.5);
  EXPECT_NEAR(static_cast<double>(ransac->poses_used), 160.0, 8.0);
  for (std::size_t i = 0; i < poses.size(); i += 5) EXPECT_FALSE(ransac->used[i]) << i;
}

TEST(Pivot, RefusesTooLittleRotationOrTooFewPoses) {
  const auto narrow = pivot_poses(100, 4, 2);
  const auto r = calibrate_pivot(narrow);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::ill_conditioned);
  EXPECT_NE(r.error().message.find("at least 20.0"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("span "), std::string::npos);
  // Spinning the pointer about its own shaft turns it a lot but cannot say where the tip is along it.
  std::vector<Rigid3> spin;
  for (int i = 0; i < 60; ++i) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0, 0, i * 6.0 * kDeg));
    T.translation() = kPivot - T.linear() * kTip;
    spin.push_back(T);
  }
  const auto spun = calibrate_pivot(spin);
  ASSERT_FALSE(spun);
  EXPECT_EQ(spun.error().code, Errc::ill_conditioned);
  EXPECT_NE(spun.error().message.find("about two axes"), std::string::npos) << spun.error().message;
  const auto one = pivot_poses(1, 30, 2);
  EXPECT_EQ(calibrate_pivot(one).error().code, Errc::invalid_argument);
  auto bad = pivot_poses(30, 30, 3);
  bad[7].translation().x() = std::nan("");
  EXPECT_NE(calibrate_pivot(bad).error().message.find("pose 7"), std::string::npos);
  bad = pivot_poses(30, 30, 3);
  bad[4].linear() *= 1.1;
  EXPECT_NE(calibrate_pivot(bad).error().message.find("not a rigid"), std::string::npos);
}

TEST(Axis, RecoversTheSpinAxisOfANeedleInAGuide) {
  // The needle's shaft in the tool frame: through (5, -3, 40), along (0.1, 0.2, 1).
  const Eigen::Vector3d a = Eigen::Vector3d(0.1, 0.2, 1).normalized();
  const Eigen::Vector3d p(5, -3, 40);
  Rigid3 T0 = Rigid3::Identity();
  T0.linear() = so3_exp(Eigen::Vector3d(0.3, -0.4, 0.2));
  T0.translation() = Eigen::Vector3d(50, 60, -400);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.15);
  std::vector<Rigid3> poses;
  for (int i = 0; i < 72; ++i) {
    // Spin about the line: translate to p, turn about a, translate back (all in the tool frame).
    Rigid3 S = Rigid3::Identity();
    S.linear() = so3_exp(a * (i * 5.0 * kDeg));
    S.translation() = p - S.linear() * p;
    Rigid3 T = T0 * S;
    T.translation() += Eigen::Vector3d(g(rng), g(rng), g(rng));
    poses.push_back(T);
  }
  const auto r = calibrate_axis(poses);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LT(std::acos(std::min(1.0, r->direction_tool.dot(a))), 0.5 * kDeg);
  const Eigen::Vector3d nearest = p - p.dot(a) * a;  // the line's point nearest the tool origin
  EXPECT_LT((r->point_tool - nearest).norm(), 0.5);
  EXPECT_LT(r->rms_mm, 0.4);
  std::vector<Rigid3> still(20, T0);
  EXPECT_EQ(calibrate_axis(still).error().code, Errc::ill_conditioned);
}

}  // namespace
}  // namespace ignav::calibration
