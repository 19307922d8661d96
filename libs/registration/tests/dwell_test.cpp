// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/dwell.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace ignav::registration {
namespace {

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
  EXPECT_FALSE(find_dwells(tip, t, DwellOptions{0.0, 1.0}));
}

}  // namespace
}  // namespace ignav::registration
