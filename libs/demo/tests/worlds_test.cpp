// SPDX-License-Identifier: BSD-3-Clause
// The demo's worlds on a small synthetic CT: what the session may know from the start, the
// scripted motion's timeline, the world's controls, and the script refusing a plan it cannot run.
#include "ignav/demo/worlds.hpp"

#include <gtest/gtest.h>

#include "ignav/navigation/session.hpp"

namespace ignav::demo {
namespace {

Volume small_ct() {
  Volume v;
  v.dimensions = {20, 20, 10};
  v.spacing_mm = {2, 2, 2};
  v.voxels.assign(v.voxel_count(), -1000.0f);
  return v;
}

Plan lego_like_plan() {
  Plan p;
  p.fiducials = {{"F-1", {0, 0, 0}}, {"F-2", {30, 0, 0}}, {"F-3", {0, 30, 0}}, {"F-4", {30, 30, 10}}};
  p.targets = {{"T-1", {15, 15, 5}}};
  return p;
}

io::ToolDefinition keyboard_tool() {
  io::ToolDefinition k;
  k.name = "Keyboard";
  k.hotspots = {{"Next", "registration.skip", Eigen::Vector3d(0, 0, 0), 10.0}};
  return k;
}

TEST(DemoWorlds, TheOpticalWorldKnowsTheTruthUnlessScripted) {
  WorldOptions o;
  o.keyboard = keyboard_tool();
  auto touring = optical_world(small_ct(), lego_like_plan(), o);
  ASSERT_TRUE(touring) << touring.error().message;
  EXPECT_TRUE(touring->tip_known && touring->registered);
  EXPECT_FALSE(touring->script);
  EXPECT_TRUE(touring->working_volume);
  EXPECT_EQ(touring->setup.reference.name, "Reference");
  EXPECT_GT(touring->setup.p_pointer_tip.norm(), 50.0);
  const auto tools = touring->tracker->tools();
  EXPECT_EQ(tools.size(), 3u) << "pointer, reference and keyboard";

  o.scripted = true;
  auto scripted = optical_world(small_ct(), lego_like_plan(), o);
  ASSERT_TRUE(scripted) << scripted.error().message;
  EXPECT_FALSE(scripted->tip_known || scripted->registered);
  ASSERT_TRUE(scripted->script);
  EXPECT_DOUBLE_EQ(scripted->script->timeline.pivot_s, 8.0);
  // Four 3 s holds and the moves between them follow the pivoting.
  EXPECT_GT(scripted->script->timeline.registration_end_s, 8.0 + 4 * 3.0);
  EXPECT_LT(scripted->script->timeline.registration_end_s, 8.0 + 4 * 4.5 + 1.0);
}

TEST(DemoWorlds, TheScriptNeedsThreeFiducials) {
  Plan two;
  two.fiducials = {{"F-1", {0, 0, 0}}, {"F-2", {30, 0, 0}}};
  WorldOptions o;
  o.scripted = true;
  const auto w = optical_world(small_ct(), two, o);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("2 fiducials"), std::string::npos) << w.error().message;
}

TEST(DemoWorlds, TheWebcamWorldNeedsItsTools) {
  WorldOptions o;
  o.pointer = "NoSuchPointer";
  const auto w = webcam_world(small_ct(), lego_like_plan(), std::filesystem::path(IGNAV_SOURCE_DIR) / "data/demo/webcam_tools.json", o);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("NoSuchPointer"), std::string::npos) << w.error().message;
}

TEST(DemoWorlds, ControlsCoverThePointerAndTouchOnlyKeysThatExist) {
  WorldOptions o;
  auto world = optical_world(small_ct(), lego_like_plan(), o);
  ASSERT_TRUE(world);
  WorldControls without_keyboard(*world, std::nullopt);
  EXPECT_EQ(without_keyboard.touch("Next", std::chrono::seconds(1)).error().code, Errc::invalid_argument);
  WorldControls controls(*world, keyboard_tool());
  EXPECT_EQ(controls.touch("Back", std::chrono::seconds(1)).error().code, Errc::not_found);
  EXPECT_TRUE(controls.touch("Next", std::chrono::seconds(1)));

  TrackingFrame f{Clock::now(), FrameId{"Tracker"}, {{FrameId{"Stylus"}, Rigid3::Identity(), ToolStatus::ok, 0}, {FrameId{"Reference"}, Rigid3::Identity(), ToolStatus::ok, 0}}};
  controls.apply(f);
  EXPECT_EQ(f.tools[0].status, ToolStatus::ok);
  controls.occlude(std::chrono::seconds(5));
  controls.apply(f);
  EXPECT_EQ(f.tools[0].status, ToolStatus::missing);
  EXPECT_EQ(f.tools[1].status, ToolStatus::ok) << "only the pointer is covered";
  EXPECT_FALSE(controls.frozen());
  controls.freeze(std::chrono::seconds(5));
  EXPECT_TRUE(controls.frozen());
}

TEST(DemoScript, WaitsForBeginThenStartsThePivot) {
  WorldOptions o;
  o.scripted = true;
  auto world = optical_world(small_ct(), lego_like_plan(), o);
  ASSERT_TRUE(world);
  navigation::Session session(lego_like_plan(), {});
  auto script = std::make_shared<DemoScript>(lego_like_plan(), *world->script, session.workflow());
  EXPECT_EQ(script->status().phase, "waiting");
  script->before_frame(0.0);
  EXPECT_EQ(session.workflow()->status().active, navigation::Step::none) << "nothing before begin()";
  script->begin();
  script->before_frame(1.0);
  EXPECT_EQ(script->status().phase, "pivot");
  EXPECT_EQ(session.workflow()->status().active, navigation::Step::pivot);
  // Past the pivoting with no poses: the calibration refuses, and the script says why.
  script->before_frame(1.0 + 8.5);
  EXPECT_EQ(script->status().phase, "failed");
  EXPECT_FALSE(script->status().failure.empty());
  EXPECT_NE(script->summary().find("phase failed"), std::string::npos);
}

}  // namespace
}  // namespace ignav::demo
