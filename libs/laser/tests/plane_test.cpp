// SPDX-License-Identifier: BSD-3-Clause
// A plane through noisy points with outliers: the truth found, the stated uncertainty matching the
// scatter of repeated fits, degenerate and bad input refused.
#include "ignav/laser/plane.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace ignav::laser {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;

/// n points on the plane through (0, 0, 300) with normal (0, -0.5, -0.866) (a light plane seen
/// from a camera), spread over 120 x 60 mm, noise sd `noise` along the normal, and `outliers` of
/// them moved up to 20 mm off it.
std::vector<Eigen::Vector3d> points_on(std::mt19937& rng, int n, double noise, int outliers) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0, -0.5, -std::sqrt(3.0) / 2);
  const Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = normal.cross(u).normalized();
  std::uniform_real_distribution<double> a(-60, 60), b(-30, 30), off(-20, 20);
  std::normal_distribution<double> e(0, noise);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.push_back(Eigen::Vector3d(0, 0, 300) + a(rng) * u + b(rng) * v + (i < outliers ? off(rng) : e(rng)) * normal);
  return out;
}

TEST(PlaneFit, FindsThePlaneThroughOutliersAndItsUncertaintyIsHonest) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0, -0.5, -std::sqrt(3.0) / 2);
  const double d_true = normal.dot(Eigen::Vector3d(0, 0, 300));
  std::mt19937 rng(11);
  double sum_angle2 = 0, sum_d2 = 0, stated_angle = 0, stated_d = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const auto pts = points_on(rng, 400, 0.1, 80);
    PlaneFitOptions o;
    o.inlier_mm = 0.5;
    o.seed = static_cast<std::uint32_t>(t + 1);
    const auto fit = fit_plane(pts, o);
    ASSERT_TRUE(fit) << fit.error().message;
    // The sign convention: d >= 0, so the normal here is the truth's opposite (d_true < 0).
    EXPECT_GE(fit->plane.d_mm, 0);
    const Eigen::Vector3d n = fit->plane.normal * (fit->plane.normal.dot(normal) < 0 ? -1 : 1);
    const double d = fit->plane.normal.dot(normal) < 0 ? -fit->plane.d_mm : fit->plane.d_mm;
    const double angle = std::acos(std::min(1.0, n.dot(normal))) * kDeg;
    EXPECT_LT(angle, 5 * fit->sigma_normal_deg);
    EXPECT_NEAR(d, d_true, 5 * fit->sigma_d_mm);
    EXPECT_LT(fit->sigma_normal_deg, 0.05);
    EXPECT_LT(fit->sigma_d_mm, 0.1);
    EXPECT_NEAR(fit->rms_mm, 0.1, 0.02);
    EXPECT_GE(fit->outliers, 70u);  // the outliers that landed within 0.5 mm of the plane stay
    sum_angle2 += angle * angle;
    sum_d2 += (d - d_true) * (d - d_true);
    stated_angle += fit->sigma_normal_deg / trials;
    stated_d += fit->sigma_d_mm / trials;
  }
  // The angle between two unit vectors has two tilt components: its RMS is about sqrt(2) times one
  // component's sigma, which the stated (larger) one bounds.
  const double measured_angle = std::sqrt(sum_angle2 / trials), measured_d = std::sqrt(sum_d2 / trials);
  EXPECT_GT(measured_angle, 0.5 * stated_angle) << measured_angle << " vs " << stated_angle;
  EXPECT_LT(measured_angle, 2.0 * stated_angle) << measured_angle << " vs " << stated_angle;
  EXPECT_GT(measured_d, 0.5 * stated_d) << measured_d << " vs " << stated_d;
  EXPECT_LT(measured_d, 2.0 * stated_d) << measured_d << " vs " << stated_d;
}

TEST(PlaneFit, ALineOrTooFewPointsAreRefused) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 50; ++i) line.emplace_back(i, 2 * i, 300);
  const auto on_line = fit_plane(line);
  ASSERT_FALSE(on_line);
  EXPECT_EQ(on_line.error().code, Errc::ill_conditioned);
  EXPECT_NE(on_line.error().message.find("lie on a line"), std::string::npos) << on_line.error().message;
  EXPECT_EQ(fit_plane(std::vector<Eigen::Vector3d>(2, Eigen::Vector3d::Ones())).error().code, Errc::invalid_argument);
  std::vector<Eigen::Vector3d> bad = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, std::nan(""), 0)};
  EXPECT_EQ(fit_plane(bad).error().code, Errc::invalid_argument);
  PlaneFitOptions o;
  o.inlier_mm = -1;
  std::mt19937 rng(1);
  EXPECT_EQ(fit_plane(points_on(rng, 10, 0.1, 0), o).error().code, Errc::invalid_argument);
}

}  // namespace
}  // namespace ignav::laser
