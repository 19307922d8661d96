// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/tool_io.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "temp_dir.hpp"

namespace ignav::io {
namespace {

std::vector<ToolDefinition> tools() {
  ToolDefinition stylus{"Stylus", "DICT_4X4_50", {}, Eigen::Vector3d(0, 0, -120.5)};
  for (int i = 0; i < 4; ++i) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0, 0.5 * std::numbers::pi * i, 0));
    T.translation() = T.linear() * Eigen::Vector3d(0, 0, 15);
    stylus.markers.push_back(MarkerDefinition{10 + i, 25.0, T});
  }
  ToolDefinition reference{"Reference", "DICT_4X4_50", {MarkerDefinition{0, 50.0, Rigid3::Identity()}}, std::nullopt};
  return {stylus, reference};
}

TEST(ToolDefinitions, RoundTrip) {
  testing::TempDir dir;
  ASSERT_TRUE(write_tool_definitions(dir / "tools.json", tools()));
  const auto back = read_tool_definitions(dir / "tools.json");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[0].name, "Stylus");
  ASSERT_EQ((*back)[0].markers.size(), 4u);
  EXPECT_EQ((*back)[0].markers[3].id, 13);
  EXPECT_TRUE((*back)[0].markers[3].T_tool_marker.isApprox(tools()[0].markers[3].T_tool_marker, 1e-12));
  ASSERT_TRUE((*back)[0].p_tool_tip_mm);
  EXPECT_EQ(*(*back)[0].p_tool_tip_mm, Eigen::Vector3d(0, 0, -120.5));
  EXPECT_FALSE((*back)[1].p_tool_tip_mm);
}

TEST(ToolDefinitions, HotspotsOfAVirtualKeyboard) {
  testing::TempDir dir;
  auto defs = tools();
  defs[1].hotspots = {{"Next view", "view.next", Eigen::Vector3d(60, 0, 0), 12.0}, {"Pivot", "pivot.start", Eigen::Vector3d(-60, 0, 0), 10.0}};
  ASSERT_TRUE(write_tool_definitions(dir / "tools.json", defs));
  const auto back = read_tool_definitions(dir / "tools.json");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ((*back)[1].hotspots.size(), 2u);
  EXPECT_EQ((*back)[1].hotspots[0].action, "view.next");
  EXPECT_EQ((*back)[1].hotspots[1].p_tool_mm, Eigen::Vector3d(-60, 0, 0));
  EXPECT_EQ((*back)[1].hotspots[0].radius_mm, 12.0);
  EXPECT_TRUE((*back)[0].hotspots.empty());
  const auto error = [](std::string_view hotspots) {
    const auto r = parse_tool_definitions(fmt::format(R"({{"name": "Keys", "dictionary": "DICT_4X4_50", "markers": [{{"id": 1, "size_mm": 30}}], "hotspots": {}}})", hotspots));
    return r ? std::string("accepted") : r.error().message;
  };
  EXPECT_NE(error(R"([{"name": "A", "action": "x", "p_tool_mm": [0, 0, 0], "radius_mm": -1}])").find("radius_mm must be a positive"), std::string::npos);
  EXPECT_NE(error(R"([{"name": "A", "action": "x", "p_tool_mm": [0, 0]}])").find("p_tool_mm must be [x, y, z]"), std::string::npos);
  EXPECT_NE(error(R"([{"name": "A", "p_tool_mm": [0, 0, 0]}])").find("\"action\""), std::string::npos);
  EXPECT_NE(error(R"([{"name": "A", "action": "x", "p_tool_mm": [0, 0, 0], "size": 3}])").find("unknown key 'size'"), std::string::npos);
  EXPECT_NE(error(R"([{"name": "A", "action": "x", "p_tool_mm": [0, 0, 0]}, {"name": "A", "action": "y", "p_tool_mm": [1, 0, 0]}])").find("two hotspots"),
            std::string::npos);
  EXPECT_NE(error(R"({"name": "A"})").find("hotspots must be a list"), std::string::npos);
  EXPECT_EQ(error(R"([{"name": "A", "action": "x", "p_tool_mm": [0, 0, 0]}])"), "accepted");
}

TEST(ToolDefinitions, RefusesBadDefinitionsNamingThePlace) {
  const auto expect_error = [](std::string_view json, std::string_view fragment) {
    const auto r = parse_tool_definitions(json);
    ASSERT_FALSE(r) << json;
    EXPECT_NE(r.error().message.find(fragment), std::string::npos) << r.error().message;
  };
  expect_error(R"({"name": "S", "dictionary": "DICT_9X9", "markers": [{"id": 1, "size_mm": 5}]})", "unknown dictionary");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 50, "size_mm": 5}]})", "outside DICT_4X4_50");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 5}, {"id": 1, "size_mm": 5}]})", "used twice");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": -5}]})", "size_mm");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 5, "T_tool_marker": [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})", "not rigid");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 5, "colour": 1}]})", "unknown key 'colour'");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": []})", "non-empty");
  expect_error(R"({"tools": [{"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 5}]}, {"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 2, "size_mm": 5}]}]})", "used twice");
  expect_error(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 5}], "tip_mm": [1, 2]})", "tip_mm");
  expect_error(R"({"name": "S", "dictionary": )", "not valid JSON");
  EXPECT_EQ(dictionary_size("DICT_6X6_250"), 250);
}

}  // namespace
}  // namespace ignav::io

namespace ignav::io {
namespace {

TEST(ToolDefinitions, RefusesAbsurdSizesAndUnposedMarkers) {
  const auto refused = [](const std::string& text, const std::string& says) {
    const auto r = parse_tool_definitions(text);
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
  };
  refused(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 1e308}]})", "at most 2000 mm, got 1e+308");
  refused(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 4294967297, "size_mm": 30}]})", "outside DICT_4X4_50");
  refused(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 30}, {"id": 2, "size_mm": 30},
             {"id": 3, "size_mm": 30, "T_tool_marker": [1,0,0,50, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})",
          "marker 1 (id 2): \"T_tool_marker\" is missing, and tool 'S' marker 0 (id 1) has none either");
  // One marker without a pose is the tool's frame itself, alone or with others posed in it.
  EXPECT_TRUE(parse_tool_definitions(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 30}]})"));
  EXPECT_TRUE(parse_tool_definitions(R"({"name": "S", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 30},
             {"id": 2, "size_mm": 30, "T_tool_marker": [1,0,0,50, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})"));
}

}  // namespace
}  // namespace ignav::io
