// SPDX-License-Identifier: BSD-3-Clause
// The similarity metrics: 1 for an image against itself, what a sign flip and a shift do to each,
// masks, and bad input.
#include "ignav/xray/metrics.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace ignav::xray {
namespace {

/// A disc and a bar on a ramp, shifted by (dx, dy) pixels, with seeded noise.
Radiograph scene(double dx, double dy, double noise = 0.0, std::uint32_t seed = 1) {
  Radiograph r{96, 80, {}};
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise > 0 ? noise : 1e-12);
  for (int row = 0; row < r.rows; ++row)
    for (int col = 0; col < r.columns; ++col) {
      const double x = col - dx, y = row - dy;
      double v = 0.002 * x;
      if (std::hypot(x - 40, y - 38) < 14) v += 1.0;
      if (x > 60 && x < 70 && y > 10 && y < 70) v += 0.6;
      r.values.push_back(static_cast<float>(v + (noise > 0 ? n(rng) : 0.0)));
    }
  return r;
}

Radiograph negated(Radiograph r) {
  for (auto& v : r.values) v = -v;
  return r;
}

TEST(Metrics, AnImageAgainstItselfScoresOneAndAShiftScoresLess) {
  const auto a = scene(0, 0);
  EXPECT_NEAR(*ncc(a, a), 1.0, 1e-9);
  EXPECT_NEAR(*gradient_correlation(a, a), 1.0, 1e-9);
  EXPECT_NEAR(*gradient_orientation(a, a), 1.0, 1e-6) << "float gradients";
  const auto shifted = scene(3, 2);
  EXPECT_LT(*ncc(a, shifted), 0.95);
  EXPECT_LT(*gradient_correlation(a, shifted), 0.5) << "edges 3 px apart barely overlap";
  EXPECT_LT(*gradient_orientation(a, shifted), 0.6);
  // Each falls as the shift grows: the basin a registration climbs.
  double last_gc = 2, last_go = 2;
  for (const double s : {0.0, 0.5, 1.0, 2.0}) {
    const auto b = scene(s, 0, 0.01, 3);
    const double gc = *gradient_correlation(a, b), go = *gradient_orientation(a, b);
    EXPECT_LT(gc, last_gc) << s;
    EXPECT_LT(go, last_go) << s;
    last_gc = gc;
    last_go = go;
  }
}

TEST(Metrics, GradientOrientationIsBlindToTheSignTheCorrelationsAreNot) {
  const auto a = scene(0, 0, 0.005, 1);
  const auto flipped = negated(scene(0, 0, 0.005, 2));
  EXPECT_LT(*ncc(a, flipped), -0.9);
  EXPECT_LT(*gradient_correlation(a, flipped), -0.5);
  EXPECT_GT(*gradient_orientation(a, flipped), 0.8) << "bone bright in one, dark in the other, still alike";
}

TEST(Metrics, AMaskComparesOnlyItsPixels) {
  const auto a = scene(0, 0);
  auto b = scene(0, 0);
  for (int row = 0; row < b.rows; ++row)
    for (int col = 60; col < b.columns; ++col) b.values[static_cast<std::size_t>(row * b.columns + col)] = 5.0f * std::sin(0.7 * row + col);
  Mask left(a.values.size(), 0);
  for (int row = 0; row < a.rows; ++row)
    for (int col = 0; col < 56; ++col) left[static_cast<std::size_t>(row * a.columns + col)] = 1;
  EXPECT_LT(*ncc(a, b), 0.5);
  EXPECT_NEAR(*ncc(a, b, left), 1.0, 1e-9);
  EXPECT_NEAR(*gradient_correlation(a, b, left), 1.0, 1e-6);
  EXPECT_NEAR(*gradient_orientation(a, b, left), 1.0, 1e-6);
}

TEST(Metrics, BadInputIsNamed) {
  const auto a = scene(0, 0);
  Radiograph small{10, 10, std::vector<float>(100, 1.0f)};
  const auto sizes = ncc(a, small);
  ASSERT_FALSE(sizes);
  EXPECT_NE(sizes.error().message.find("differ in size"), std::string::npos);
  Radiograph flat{96, 80, std::vector<float>(96 * 80, 2.0f)};
  EXPECT_EQ(ncc(a, flat).error().code, Errc::ill_conditioned);
  EXPECT_EQ(gradient_orientation(a, flat).error().code, Errc::ill_conditioned);
  EXPECT_FALSE(ncc(a, a, Mask(5, 1)));
  EXPECT_FALSE(gradient_orientation(a, a, {}, {.strength = -1}));
}

}  // namespace
}  // namespace ignav::xray
