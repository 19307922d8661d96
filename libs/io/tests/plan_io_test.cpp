// SPDX-License-Identifier: BSD-3-Clause
// Plans as Slicer markups: round trip, what names a target list, lines, and a missing file.
#include "ignav/io/plan_io.hpp"

#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace ignav::io {
namespace {

using testing::TempDir;
using testing::write_text;

Plan sample_plan() {
  Plan plan;
  plan.fiducials = {{"F-1", {1, 2, 3}}, {"F-2", {-10.5, 20, 30}}, {"F-3", {4, -5, 6.25}}};
  plan.targets = {{"tumour", {7, 8, 9}}};
  plan.trajectories = {{"biopsy", {0, 0, 50}, {7, 8, 9}}};
  return plan;
}

TEST(PlanIo, RoundTripKeepsEveryPointAndLabel) {
  TempDir dir;
  const Plan plan = sample_plan();
  ASSERT_TRUE(write_plan(dir / "plan.mrk.json", plan));
  const auto back = read_plan(dir / "plan.mrk.json");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->fiducials.size(), 3u);
  ASSERT_EQ(back->targets.size(), 1u);
  ASSERT_EQ(back->trajectories.size(), 1u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back->fiducials[i].label, plan.fiducials[i].label);
    EXPECT_LT((back->fiducials[i].p_lps_mm - plan.fiducials[i].p_lps_mm).norm(), 1e-9);
  }
  EXPECT_EQ(back->targets[0].label, "tumour");
  EXPECT_EQ(back->trajectories[0].label, "biopsy");
  EXPECT_LT((back->trajectories[0].entry_lps_mm - Eigen::Vector3d(0, 0, 50)).norm(), 1e-9);
  EXPECT_LT((back->trajectories[0].target_lps_mm - Eigen::Vector3d(7, 8, 9)).norm(), 1e-9);
  EXPECT_FALSE(std::filesystem::exists(dir / ".plan.mrk.json.saving.mrk.json"));  // the temporary is gone
}

TEST(PlanIo, AMissingFileIsAnEmptyPlan) {
  TempDir dir;
  const auto plan = read_plan(dir / "new.mrk.json");
  ASSERT_TRUE(plan);
  EXPECT_TRUE(plan->fiducials.empty() && plan->targets.empty() && plan->trajectories.empty());
}

TEST(PlanIo, ListsNamedLikeTargetsAreTargetsAndUndefinedPointsAreSkipped) {
  std::vector<Markup> markups{{"Fiducial", "My TARGET list", {{"a", {1, 1, 1}, true, ""}, {"b", {0, 0, 0}, false, ""}}},
                              {"Fiducial", "landmarks", {{"", {2, 2, 2}, true, ""}}},
                              {"Curve", "ignored", {{"c", {3, 3, 3}, true, ""}}}};
  const auto plan = plan_from_markups(markups);
  ASSERT_TRUE(plan);
  ASSERT_EQ(plan->targets.size(), 1u);
  EXPECT_EQ(plan->targets[0].label, "a");
  ASSERT_EQ(plan->fiducials.size(), 1u);
  EXPECT_EQ(plan->fiducials[0].label, "landmarks-1");  // an unlabelled point gets its list's name
  EXPECT_TRUE(plan->trajectories.empty());
}

TEST(PlanIo, ALineWithoutTwoDefinedPointsIsNamed) {
  std::vector<Markup> markups{{"Line", "path", {{"entry", {0, 0, 0}, true, ""}, {"target", {1, 1, 1}, false, ""}}}};
  const auto plan = plan_from_markups(markups);
  ASSERT_FALSE(plan);
  EXPECT_NE(plan.error().message.find("'path'"), std::string::npos) << plan.error().message;
  EXPECT_NE(plan.error().message.find("1 defined point"), std::string::npos) << plan.error().message;
}

TEST(PlanIo, ACorruptFileSaysWhichFile) {
  TempDir dir;
  write_text(dir / "bad.mrk.json", "{\"markups\": [");
  const auto plan = read_plan(dir / "bad.mrk.json");
  ASSERT_FALSE(plan);
  EXPECT_NE(plan.error().message.find("bad.mrk.json"), std::string::npos) << plan.error().message;
}

TEST(PlanIo, TargetPointsListTargetsThenTrajectoryTargets) {
  const auto points = target_points(sample_plan());
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].label, "tumour");
  EXPECT_EQ(points[1].label, "biopsy");
}

}  // namespace
}  // namespace ignav::io
