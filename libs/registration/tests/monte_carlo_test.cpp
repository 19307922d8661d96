// SPDX-License-Identifier: BSD-3-Clause
// The Monte Carlo cross-validation: its FLE estimate recovers the FLE put in, its measured TRE
// agrees with the Fitzpatrick-West-Maurer prediction, TRE falls as N grows, and FRE does not
// predict one registration's TRE.
#include "ignav/registration/monte_carlo.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace ignav::registration {
namespace {

std::vector<Eigen::Vector3d> pool(std::size_t n) {
  // Points on an ellipsoid of 80 x 60 x 40 mm semi-axes, like fiducials on an organ.
  std::mt19937 rng(9);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d u = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    out.emplace_back(80 * u.x(), 60 * u.y(), 40 * u.z());
  }
  return out;
}

TEST(MonteCarlo, EstimatesAndPredictionsAgreeWithTheTruth) {
  MonteCarloOptions o;
  o.repetitions = 400;
  o.fle_mm = 1.0;
  int calls = 0;
  o.progress = [&](double f) {
    ++calls;
    EXPECT_LE(f, 1.0);
    return true;
  };
  const auto rows = registration_monte_carlo(pool(40), o);
  ASSERT_TRUE(rows) << rows.error().message;
  ASSERT_EQ(rows->size(), 16u);
  EXPECT_GT(calls, 16);
  for (const auto& r : *rows) {
    // Within 8 % (sized over these runs: the worst was 4 %).
    EXPECT_NEAR(r.fle_estimate_rms_mm, 1.0, 0.08) << r.points;
    EXPECT_NEAR(r.tre_rms_mm, r.predicted_tre_rms_mm, 0.08 * r.predicted_tre_rms_mm) << r.points;
    EXPECT_LT(std::abs(r.fre_tre_correlation), 0.2) << r.points;  // FRE says nothing about this registration's TRE
    EXPECT_GE(r.tre_p95_mm, r.tre_rms_mm);
  }
  EXPECT_LT(rows->back().tre_rms_mm, 0.7 * rows->front().tre_rms_mm);  // 20 points against 5
  // Deterministic whatever the threads did.
  const auto again = registration_monte_carlo(pool(40), o);
  ASSERT_TRUE(again);
  EXPECT_DOUBLE_EQ(again->front().tre_rms_mm, rows->front().tre_rms_mm);
}

TEST(MonteCarlo, BadInput) {
  MonteCarloOptions o;
  EXPECT_FALSE(registration_monte_carlo(pool(20), o));  // no target left with 20 drawn
  o.min_points = 2;
  EXPECT_FALSE(registration_monte_carlo(pool(40), o));
  o.min_points = 8;
  o.max_points = 6;
  EXPECT_FALSE(registration_monte_carlo(pool(40), o));
  o = MonteCarloOptions{};
  o.fle_mm = std::nan("");
  EXPECT_FALSE(registration_monte_carlo(pool(40), o));
  o = MonteCarloOptions{};
  o.repetitions = 0;
  EXPECT_FALSE(registration_monte_carlo(pool(40), o));
  o = MonteCarloOptions{};
  o.progress = [](double) { return false; };
  EXPECT_FALSE(registration_monte_carlo(pool(40), o));
}

}  // namespace
}  // namespace ignav::registration
