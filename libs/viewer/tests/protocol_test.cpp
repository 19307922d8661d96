// SPDX-License-Identifier: BSD-3-Clause
// The page's protocol: what each message holds when, the page's plan checked, the mesh's bytes.
#include "ignav/viewer/protocol.hpp"

#include <cstring>

#include <gtest/gtest.h>

#include "ignav/viewer/xray_page.hpp"
#include "protocol_samples.hpp"

namespace ignav::viewer {
namespace {

const nlohmann::json& sample(const std::string& name) {
  static const auto samples = testing::protocol_samples();
  for (const auto& s : samples)
    if (s.name == name) return s.message;
  throw std::runtime_error("no sample " + name);
}

TEST(ViewerProtocol, AShownPointerCarriesItsTipAndGuidance) {
  const auto& s = sample("shown");
  EXPECT_EQ(s["type"], "state");
  EXPECT_EQ(s["visibility"], "ok");
  EXPECT_DOUBLE_EQ(s["age_ms"].get<double>(), 12.0);
  EXPECT_EQ(s["tip_lps_mm"], nlohmann::json::array({10.0, 20.0, 30.0}));
  EXPECT_EQ(s["targets"][0]["distance_mm"], 12.5);
  EXPECT_NEAR(s["trajectories"][0]["angle_deg"].get<double>(), 0.1 * 180 / 3.141592653589793, 1e-9);
  EXPECT_EQ(s["tools"][1], (nlohmann::json{{"name", "Reference"}, {"status", "MISSING"}})) << "an unseen tool has no position";
  EXPECT_EQ(s["keyboard"]["last"]["seq"], 3);
  EXPECT_EQ(s["session"]["camera"]["views"], 12);
  EXPECT_EQ(s["tracker_error"], "a frame came late");
}

TEST(ViewerProtocol, ASeenButUnregisteredPointerShowsNothingInTheImage) {
  const auto& s = sample("unregistered");
  EXPECT_EQ(s["visibility"], "unregistered");
  for (const char* key : {"tip_lps_mm", "pointing_lps", "targets", "trajectories"}) EXPECT_FALSE(s.contains(key)) << key;
  EXPECT_TRUE(s.contains("workflow"));
  EXPECT_FALSE(s.contains("tracker_error"));
  EXPECT_EQ(s["tools"].size(), 2u);
}

TEST(ViewerProtocol, WorkflowStatusSaysWhatIsUnknownAsNull) {
  navigation::WorkflowStatus w;
  const auto j = workflow_json(w);
  EXPECT_TRUE(j["registration"]["fre_mm"].is_null());
  EXPECT_TRUE(j["surface"]["coverage"].is_null());
  EXPECT_FALSE(j["pivot"].contains("rms_mm"));
  EXPECT_EQ(sample("workflow")["registration"]["rejected_touches"], 1);
}

TEST(ViewerProtocol, PlanRoundTrips) {
  Plan plan;
  plan.fiducials = {{"F-1", {1, 2, 3}}, {"F-2", {4, 5, 6}}};
  plan.trajectories = {{"P", {0, 0, 0}, {0, 0, 10}}};
  const auto back = plan_from_json(plan_to_json(plan));
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->fiducials.size(), 2u);
  EXPECT_EQ(back->fiducials[1].label, "F-2");
  EXPECT_EQ(back->trajectories[0].target_lps_mm, Eigen::Vector3d(0, 0, 10));
}

TEST(ViewerProtocol, ThePagesPlanIsCheckedAndTheErrorNamesTheItem) {
  using nlohmann::json;
  const std::vector<std::pair<json, std::string>> bad{
      {json::array(), "JSON object"},
      {{{"fiducials", {{{"label", ""}, {"p_lps_mm", {1, 2, 3}}}}}}, "empty label"},
      {{{"fiducials", {{{"label", "A"}, {"p_lps_mm", {1, 2, 3}}}, {{"label", "A"}, {"p_lps_mm", {1, 2, 3}}}}}}, "'A' twice"},
      {{{"targets", {{{"label", "T"}, {"p_lps_mm", {1, "x", 3}}}}}}, "three finite numbers"},
      {{{"targets", {{{"label", "T"}, {"p_lps_mm", {1, 2}}}}}}, "[x, y, z]"},
      {{{"trajectories", {{{"label", "P"}, {"entry_lps_mm", {1, 2, 3}}, {"target_lps_mm", {1, 2, 3}}}}}}, "entry on its target"},
      {{{"trajectories", json::object()}}, "must be a list"},
  };
  for (const auto& [doc, expected] : bad) {
    const auto plan = plan_from_json(doc);
    ASSERT_FALSE(plan) << doc.dump();
    EXPECT_NE(plan.error().message.find(expected), std::string::npos) << plan.error().message;
  }
}

TEST(ViewerProtocol, AMeshIsCountsThenPointsThenTriangles) {
  Mesh m;
  m.points = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  m.triangles = {{0, 1, 2}};
  const std::string body = encode_mesh(m);
  ASSERT_EQ(body.size(), 8u + 3 * 12 + 12);
  std::uint32_t counts[2];
  std::memcpy(counts, body.data(), 8);
  EXPECT_EQ(counts[0], 3u);
  EXPECT_EQ(counts[1], 1u);
  float p[3];
  std::memcpy(p, body.data() + 8 + 12, 12);
  EXPECT_EQ(p[1], 5.0f);
  std::uint32_t t[3];
  std::memcpy(t, body.data() + 8 + 36, 12);
  EXPECT_EQ(t[2], 2u);
}

TEST(ViewerProtocol, ARefusalNamesTheActionAndSurvivesBadUtf8) {
  const auto j = nlohmann::json::parse(error_message("sim.touch", "no hotspot '\xff'"));
  EXPECT_EQ(j["type"], "error");
  EXPECT_EQ(j["action"], "sim.touch");
}

TEST(ViewerProtocol, TheXrayStateSaysWhatIsNotKnownYetAsNull) {
  const auto& full = sample("xray_state");
  EXPECT_EQ(full["phase"], "done");
  EXPECT_EQ(full["search"]["levels"], 3);
  EXPECT_EQ(full["history"][1]["stage"], "component");
  // T_ct_component = T_carm_ct^-1 T_carm_component: with T_carm_ct the identity, the component's.
  EXPECT_EQ(full["T_ct_component"][3], 1.0);
  EXPECT_EQ(full["T_ct_component"][11], 3.0);
  const auto& loaded = sample("xray_loaded");
  for (const char* key : {"search", "T_carm_component", "T_ct_component", "result"}) EXPECT_TRUE(loaded[key].is_null()) << key;
}

TEST(ViewerProtocol, AnOverlayQueryIsCheckedWhereItEnters) {
  EXPECT_EQ(parse_overlay_query("view=2&at=start", 3).value(), std::make_pair(std::size_t{2}, true));
  EXPECT_EQ(parse_overlay_query("at=best&view=0&revision=4", 3).value(), std::make_pair(std::size_t{0}, false));
  EXPECT_EQ(parse_overlay_query("view=1", 3).value(), std::make_pair(std::size_t{1}, false)) << "best by default";
  for (const char* bad : {"", "view=3", "view=-1", "view=1x", "view=", "views=1", "view=99999999999999999999"}) {
    const auto r = parse_overlay_query(bad, 3);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find("from 0 to 2"), std::string::npos) << r.error().message;
  }
  const auto at = parse_overlay_query("view=0&at=end", 3);
  ASSERT_FALSE(at);
  EXPECT_NE(at.error().message.find("expected start or best"), std::string::npos);
}

}  // namespace
}  // namespace ignav::viewer
