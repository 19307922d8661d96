// SPDX-License-Identifier: BSD-3-Clause
// The navigation session: the visibility rule with readiness, what each frame gives to record and
// to stream, the keyboard driving the workflows, and a script's hooks.
#include "ignav/navigation/session.hpp"

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::navigation {
namespace {

using std::chrono::milliseconds;

Rigid3 at(const Eigen::Vector3d& p, double angle_rad = 0.0) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0, angle_rad, 0));
  T.translation() = p;
  return T;
}

TrackingFrame frame(Clock::time_point t, const Rigid3& T_tracker_pointer, ToolStatus pointer = ToolStatus::ok,
                    ToolStatus reference = ToolStatus::ok) {
  return {t,
          FrameId{"Tracker"},
          {{FrameId{"Stylus"}, T_tracker_pointer, pointer, 0}, {FrameId{"Reference"}, at({100, 0, 0}), reference, 0}, {FrameId{"Keyboard"}, at({0, 200, 0}), ToolStatus::ok, 0}}};
}

Plan plan() {
  Plan p;
  p.fiducials = {{"F-1", {0, 0, 0}}, {"F-2", {50, 0, 0}}, {"F-3", {0, 50, 0}}};
  p.targets = {{"T-1", {10, 0, 0}}};
  p.trajectories = {{"P-1", {0, 0, 100}, {0, 0, 0}}};
  return p;
}

SessionOptions ready_options() {
  SessionOptions o;
  o.pointer.p_pointer_tip = {0, 0, -100};
  o.pointer.T_image_reference = at({5, 5, 5});
  o.tip_known = o.registered = true;
  return o;
}

TEST(Session, ShowsThePointerOnlyWhenSeenFreshCalibratedAndRegistered) {
  const auto t0 = Clock::now();
  Session unready(plan(), SessionOptions{});
  EXPECT_EQ(unready.state(t0).visibility, Visibility::no_data);
  (void)unready.on_frame(frame(t0, at({100, 0, 50})));
  const auto u = unready.state(t0);
  EXPECT_EQ(u.visibility, Visibility::unregistered);
  EXPECT_TRUE(u.targets.empty()) << "nothing to guide with before registration";

  Session ready(plan(), ready_options());
  (void)ready.on_frame(frame(t0, at({100, 0, 150})));
  const auto s = ready.state(t0 + milliseconds(10));
  ASSERT_EQ(s.visibility, Visibility::ok);
  // The tip: 100 mm below the pointer's origin, which lies 150 mm above the reference; the
  // registration shifts everything by (5, 5, 5).
  EXPECT_LT((s.tip_lps_mm - Eigen::Vector3d(5, 5, 55)).norm(), 1e-9);
  ASSERT_EQ(s.targets.size(), 1u);
  EXPECT_NEAR(s.targets[0].guidance.distance_mm, (Eigen::Vector3d(10, 0, 0) - s.tip_lps_mm).norm(), 1e-9);
  ASSERT_EQ(s.trajectories.size(), 1u);
  EXPECT_EQ(s.tools.size(), 3u);
  EXPECT_EQ(s.tools_frame, "Tracker");
  EXPECT_EQ(ready.state(t0 + milliseconds(400)).visibility, Visibility::stale);
  (void)ready.on_frame(frame(t0, at({100, 0, 150}), ToolStatus::ok, ToolStatus::out_of_view));
  EXPECT_EQ(ready.state(t0).visibility, Visibility::reference_not_seen);
  EXPECT_GT(ready.state(t0).seq, s.seq);
}

TEST(Session, RecordsTheFrameWithTipAndRegistrationInvalidUntilKnown) {
  const auto t0 = Clock::now();
  Session session(plan(), SessionOptions{});
  (void)session.on_frame(frame(t0, at({100, 0, 50})));
  const auto out = session.on_frame(frame(t0 + milliseconds(500), at({100, 0, 50})));
  EXPECT_DOUBLE_EQ(out.t_s, 0.5);
  ASSERT_EQ(out.record.size(), 3u);
  EXPECT_EQ(out.record[0].tools.size(), 3u);
  EXPECT_EQ(out.record[1].tracker.name, "Stylus");
  EXPECT_EQ(out.record[1].tools[0].tool, tip_frame(FrameId{"Stylus"}));
  EXPECT_EQ(out.record[1].tools[0].status, ToolStatus::invalid);
  EXPECT_EQ(out.record[2].tracker.name, "Image");
  EXPECT_EQ(out.record[2].tools[0].tool.name, "Reference");
  EXPECT_EQ(out.record[2].tools[0].status, ToolStatus::invalid);

  Session ready(plan(), ready_options());
  const auto known = ready.on_frame(frame(t0, at({100, 0, 50})));
  EXPECT_EQ(known.record[1].tools[0].status, ToolStatus::ok);
  EXPECT_EQ(known.record[1].tools[0].T_tracker_tool.translation(), Eigen::Vector3d(0, 0, -100));
  EXPECT_EQ(known.record[2].tools[0].status, ToolStatus::ok);
}

TEST(Session, StreamsWhatIsKnownAndAnUnseenPointerAsMissing) {
  const auto t0 = Clock::now();
  Session unready(plan(), SessionOptions{});
  auto out = unready.on_frame(frame(t0, at({100, 0, 50})));
  ASSERT_EQ(out.stream.size(), 2u) << "the pointer against the reference, the reference in the tracker";
  EXPECT_EQ(out.stream[0].tracker.name, "Reference");
  ASSERT_EQ(out.stream[0].tools.size(), 1u) << "no tip before the pivot calibration";
  EXPECT_LT((out.stream[0].tools[0].T_tracker_tool.translation() - Eigen::Vector3d(0, 0, 50)).norm(), 1e-9);
  EXPECT_EQ(out.stream[1].tracker.name, "Tracker");

  Session ready(plan(), ready_options());
  out = ready.on_frame(frame(t0, at({100, 0, 150})));
  ASSERT_EQ(out.stream.size(), 3u);
  EXPECT_EQ(out.stream[0].tools.size(), 2u);
  EXPECT_EQ(out.stream[1].tracker.name, "Ras");
  // LPS (5, 5, 55) is RAS (-5, -5, 55).
  EXPECT_LT((out.stream[1].tools[0].T_tracker_tool.translation() - Eigen::Vector3d(-5, -5, 55)).norm(), 1e-9);
  out = ready.on_frame(frame(t0, at({100, 0, 150}), ToolStatus::missing));
  for (const auto& t : out.stream[0].tools) EXPECT_EQ(t.status, ToolStatus::missing);
  EXPECT_EQ(out.stream[1].tools[0].status, ToolStatus::missing);
}

TEST(Session, AKeyHeldOnTheKeyboardRunsItsActionOnce) {
  auto keys = VirtualKeyboard::create({{"Pivot", "pivot.start", {0, 0, 0}, 10}, {"Axial", "view.axial", {40, 0, 0}, 10}}, std::chrono::seconds(1));
  ASSERT_TRUE(keys);
  SessionOptions o = ready_options();
  o.keyboard = KeyboardSetup{FrameId{"Keyboard"}, std::move(*keys)};
  Session session(plan(), std::move(o));
  const auto t0 = Clock::now();
  const Rigid3 on_key = at({0, 200, 100});  // the tip (100 mm below) on the panel's origin
  for (int i = 0; i <= 40; ++i) (void)session.on_frame(frame(t0 + milliseconds(30 * i), on_key));
  auto s = session.state(t0 + milliseconds(1200));
  ASSERT_TRUE(s.keyboard);
  ASSERT_TRUE(s.keyboard->last);
  EXPECT_EQ(s.keyboard->last->name, "Pivot");
  EXPECT_EQ(s.keyboard->last->result, "ok");
  EXPECT_EQ(s.keyboard->last->seq, 1u);
  EXPECT_EQ(s.keyboard->touching, "Pivot");
  EXPECT_EQ(s.workflow.active, Step::pivot);
  // The tip moves to the view key: the page's own action is passed on, not run by the session.
  const Rigid3 on_view_key = at({40, 200, 100});
  for (int i = 41; i <= 90; ++i) (void)session.on_frame(frame(t0 + milliseconds(30 * i), on_view_key));
  s = session.state(t0 + milliseconds(2700));
  ASSERT_TRUE(s.keyboard->last);
  EXPECT_EQ(s.keyboard->last->seq, 2u);
  EXPECT_EQ(s.keyboard->last->name, "Axial");
  EXPECT_EQ(s.keyboard->last->result, "ok");
  EXPECT_EQ(s.workflow.active, Step::pivot);
  // Resting there fires nothing more.
  for (int i = 91; i <= 150; ++i) (void)session.on_frame(frame(t0 + milliseconds(30 * i), on_view_key));
  EXPECT_EQ(session.state(t0 + milliseconds(4500)).keyboard->last->seq, 2u);
}

TEST(Session, AnUnknownCommandIsNamed) {
  Session session(plan(), SessionOptions{});
  const auto ok = session.command("pivot.begin");
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::invalid_argument);
  EXPECT_NE(ok.error().message.find("'pivot.begin'"), std::string::npos);
  EXPECT_TRUE(session.command("pivot.start"));
  EXPECT_EQ(session.state(Clock::now()).workflow.active, Step::pivot);
}

struct RecordingScript final : SessionScript {
  std::vector<double> times;
  std::vector<Step> active_then;  ///< the workflow's step when each frame came: the script acts first
  std::shared_ptr<Workflow> workflow;
  int begun = 0;
  void begin() override { ++begun; }
  void before_frame(double t_s) override {
    times.push_back(t_s);
    active_then.push_back(workflow->status().active);
    if (times.size() == 2) (void)workflow->start_pivot();
  }
  [[nodiscard]] ScriptStatus status() const override {
    ScriptStatus s;
    s.phase = "pivot";
    return s;
  }
};

TEST(Session, AScriptSeesEachFrameFirstAndReportsWithTheState) {
  Session session(plan(), ready_options());
  auto script = std::make_shared<RecordingScript>();
  script->workflow = session.workflow();
  session.set_script(script);
  session.begin_script();
  const auto t0 = Clock::now();
  for (int i = 0; i < 3; ++i) (void)session.on_frame(frame(t0 + milliseconds(100 * i), at({100, 0, 150})));
  EXPECT_EQ(script->begun, 1);
  ASSERT_EQ(script->times.size(), 3u);
  EXPECT_DOUBLE_EQ(script->times[0], 0.0);
  EXPECT_NEAR(script->times[2], 0.2, 1e-9);
  EXPECT_EQ(script->active_then[1], Step::none);
  EXPECT_EQ(script->active_then[2], Step::pivot);
  const auto s = session.state(t0);
  ASSERT_TRUE(s.script);
  EXPECT_EQ(s.script->phase, "pivot");
  EXPECT_EQ(s.workflow.pivot.poses, 2u) << "the frame the script started the pivot at is the pivot's first";
}

}  // namespace
}  // namespace ignav::navigation
