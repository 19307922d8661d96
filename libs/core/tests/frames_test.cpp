// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/frames.hpp"

#include <gtest/gtest.h>

namespace ignav {
namespace {

TEST(PatientSpace, RasAndLpsDifferInTheSignsOfXAndY) {
  // A point 10 mm to the patient's left, 20 mm posterior, 30 mm superior (LPS) is x = -10,
  // y = -20, z = 30 in RAS; the flip is its own inverse.
  EXPECT_TRUE((T_ras_lps() * Eigen::Vector3d(10, 20, 30)).isApprox(Eigen::Vector3d(-10, -20, 30)));
  EXPECT_TRUE((T_ras_lps() * T_ras_lps()).isApprox(Rigid3::Identity()));
  EXPECT_DOUBLE_EQ(T_ras_lps().linear().determinant(), 1.0) << "a rotation about z by pi, not a mirror";
}

TEST(WireName, SpellsFromToTo) {
  EXPECT_EQ(wire_name(FrameId{"Tracker"}, FrameId{"Probe"}), "ProbeToTracker");
}

TEST(WireName, ParsesTheFieldsNames) {
  const auto a = parse_wire_name("StylusTipToReference");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->from.name, "StylusTip");
  EXPECT_EQ(a->to.name, "Reference");
  const auto b = parse_wire_name("TrackerToolToReference");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->from.name, "TrackerTool");
  const auto c = parse_wire_name("StylusToToolTip");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->from.name, "Stylus");
  EXPECT_EQ(c->to.name, "ToolTip");
  EXPECT_FALSE(parse_wire_name("Stylus"));
  EXPECT_FALSE(parse_wire_name("ToReference"));
  EXPECT_FALSE(parse_wire_name("StylusTo"));
  EXPECT_FALSE(parse_wire_name("Stylustoreference"));
}

TEST(WireName, RoundTrips) {
  for (const auto& [to, from] : {std::pair{"Reference", "Stylus"}, {"Tracker", "ReferenceTool"}, {"RAS", "Image"}}) {
    const auto parsed = parse_wire_name(wire_name(FrameId{to}, FrameId{from}));
    ASSERT_TRUE(parsed);
    EXPECT_EQ(parsed->to.name, to);
    EXPECT_EQ(parsed->from.name, from);
  }
}

}  // namespace
}  // namespace ignav
