// SPDX-License-Identifier: BSD-3-Clause
// ignav robot align in-process: a simulated robot on its server, a CT of its holder, a plan; the
// robot aligned over the network, then a rescan at the pose it reached showing the axis on the
// path. And what must be refused: a path beyond the travel, a symmetric model, a plan without a
// path, no robot; a holder partly outside the scan warned of; a truncated CT.
#include "ignav/tasks/robot.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "../../io/tests/temp_dir.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/sim/needle_holder.hpp"
#include "ignav/sim/simulated_needle_robot.hpp"
#include "ignav/streaming/robot_server.hpp"
#include "ignav/tasks/simulate.hpp"

namespace ignav::tasks {
namespace {

using io::testing::TempDir;

sim::SimulatedNeedleRobotOptions quick() {
  sim::SimulatedNeedleRobotOptions o;
  o.max_speed_mm_s = 40.0;
  o.max_accel_mm_s2 = 400.0;
  return o;
}

struct RobotOnline {
  sim::SimulatedNeedleRobot robot{quick()};
  std::unique_ptr<streaming::igtl::RobotServer> server;
  RobotOnline() {
    EXPECT_TRUE(robot.connect());
    EXPECT_TRUE(robot.enable());
    streaming::igtl::RobotServerOptions o;
    o.server.port = 0;
    auto s = streaming::igtl::RobotServer::start(robot, o);
    if (!s) throw std::runtime_error(s.error().message);
    server = std::move(*s);
  }
  [[nodiscard]] Endpoint at() const { return {"127.0.0.1", server->port()}; }
};

/// A path through the holder's frame at home: the target `below` mm down its axis and moved across.
Trajectory path_from(const Rigid3& T_lps_holder, const Eigen::Vector3d& target_holder, const Eigen::Vector3d& entry_holder) {
  return {"Path", T_lps_holder * entry_holder, T_lps_holder * target_holder};
}

struct Scene {
  TempDir dir;
  RobotOnline online;
  RobotAlignOptions align;
  Rigid3 T_lps_robot = Rigid3::Identity();
  Scene() {
    NeedleHolderCtTaskOptions o;
    o.out = dir / "home.nrrd";
    o.model = dir / "beads.txt";
    o.robot = online.at();
    auto made = simulate_needle_holder(o);
    if (!made) throw std::runtime_error(made.error().message);
    T_lps_robot = sim::robot_on_table(o.scene);
    align.fiducials.ct = o.out;
    align.fiducials.model = o.model;
    align.plan = dir / "plan.mrk.json";
    align.robot = online.at();
    align.move_timeout = std::chrono::seconds(20);
  }
  void plan(const Trajectory& t) { ASSERT_TRUE(io::write_plan(align.plan, Plan{{}, {}, {t}})); }
};

TEST(RobotAlign, AlignsTheRobotToThePlanAndARescanShowsTheAxisOnThePath) {
  Scene s;
  const Rigid3 home = s.T_lps_robot * robot::holder_pose(s.online.robot.geometry(), {0, 0, 0, 0});
  const Trajectory path = path_from(home, {4, -3, -60}, {-2, 2, 35});
  s.plan(path);
  std::vector<std::string> stages;
  s.align.progress = [&](std::string_view line) { stages.emplace_back(line); };
  auto r = align_robot(s.align);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GE(stages.size(), 3u);
  EXPECT_EQ((*r)["detection"]["matched"], 19);
  EXPECT_LT((*r)["achieved"]["target_offset_mm"].get<double>(), 0.01) << "where the registration says the axis is";
  const robot::Joints reached = (*r)["reached_joints_mm"].get<robot::Joints>();
  EXPECT_NE(reached, (robot::Joints{0, 0, 0, 0}));

  // The truth: the axis where the robot really put it, against the path.
  const Rigid3 truly = s.T_lps_robot * robot::holder_pose(s.online.robot.geometry(), reached);
  const auto truth = axis_error(truly, path);
  EXPECT_LT(truth.target_offset_mm, 0.25) << "the study's tip error";
  EXPECT_LT(truth.angle_deg, 0.3);

  // The rescan at that pose, its beads detected: the validation the study did with known positions.
  NeedleHolderCtTaskOptions again;
  again.out = s.dir / "moved.nrrd";
  again.robot = s.online.at();
  again.scene.seed = 7;
  ASSERT_TRUE(simulate_needle_holder(again));
  auto ct = io::read_volume(again.out);
  ASSERT_TRUE(ct);
  auto model = io::read_points(s.align.fiducials.model);
  ASSERT_TRUE(model);
  auto found = find_holder(*ct, *model, s.align.fiducials);
  ASSERT_TRUE(found) << found.error().message;
  const auto seen = axis_error(found->match.T_candidates_model, path);
  EXPECT_LT(seen.target_offset_mm, 0.25);
  EXPECT_LT(seen.angle_deg, 0.3);
  EXPECT_LT((found->match.T_candidates_model.translation() - truly.translation()).norm(), 0.1);
}

TEST(RobotAlign, APathBeyondTheTravelIsRefusedNamingTheJointAndNothingMoves) {
  Scene s;
  const Rigid3 home = s.T_lps_robot * robot::holder_pose(s.online.robot.geometry(), {0, 0, 0, 0});
  s.plan(path_from(home, {45, 0, -60}, {45, 0, 30}));
  auto r = align_robot(s.align);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::device);
  EXPECT_NE(r.error().message.find("beyond its 19 mm travel"), std::string::npos) << r.error().message;
  EXPECT_EQ(s.online.robot.status().joints, (robot::Joints{0, 0, 0, 0}));
  EXPECT_FALSE(s.online.server->active_client()) << "control was released";
}

TEST(RobotAlign, RefusesPlansWithoutThePathAndARobotThatIsNotThere) {
  Scene s;
  s.align.plan = s.dir / "none.mrk.json";
  auto missing = align_robot(s.align);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::not_found);
  s.align.plan = s.dir / "plan.mrk.json";
  ASSERT_TRUE(io::write_plan(s.align.plan, Plan{{{"F1", {1, 2, 3}}}, {}, {}}));
  auto no_path = align_robot(s.align);
  ASSERT_FALSE(no_path);
  EXPECT_NE(no_path.error().message.find("no trajectory"), std::string::npos) << no_path.error().message;
  ASSERT_TRUE(io::write_plan(s.align.plan, Plan{{}, {}, {{"A", {0, 0, 10}, {0, 0, -10}}, {"B", {1, 0, 10}, {1, 0, -10}}}}));
  auto two = align_robot(s.align);
  ASSERT_FALSE(two);
  EXPECT_NE(two.error().message.find("A, B"), std::string::npos) << two.error().message;
  s.align.trajectory = "C";
  auto unknown = align_robot(s.align);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("no trajectory 'C'"), std::string::npos) << unknown.error().message;
  s.align.trajectory = "A";
  s.align.robot = {"127.0.0.1", 1};
  auto offline = align_robot(s.align);
  ASSERT_FALSE(offline);
  EXPECT_NE(offline.error().message.find("127.0.0.1:1"), std::string::npos) << offline.error().message;
}

TEST(RobotAlign, ASymmetricModelIsNotMovedOnAGuess) {
  TempDir dir;
  RobotOnline online;
  NeedleHolderCtTaskOptions o;
  o.scene.beads_holder_mm = sim::spiral_bead_model(19, 9.0, 54.0, 1.25, 0.0);  // evenly spaced: two labellings fit
  o.out = dir / "sym.nrrd";
  o.model = dir / "sym.txt";
  ASSERT_TRUE(simulate_needle_holder(o));
  RobotAlignOptions a;
  a.fiducials.ct = o.out;
  a.fiducials.model = o.model;
  a.plan = dir / "plan.mrk.json";
  a.robot = online.at();
  ASSERT_TRUE(io::write_plan(a.plan, Plan{{}, {}, {{"P", {0, 0, 30}, {0, 0, -50}}}}));
  auto r = align_robot(a);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::ill_conditioned);
  EXPECT_NE(r.error().message.find("ambiguous"), std::string::npos) << r.error().message;
  EXPECT_FALSE(online.server->active_client());
}

TEST(FindHolder, AHolderPartlyOutsideTheScanIsMatchedOnWhatIsInsideAndSaysSo) {
  sim::NeedleHolderCtOptions o;
  Rigid3 T = sim::default_holder_pose(o);
  T.translation() = Eigen::Vector3d(0, 0, 30);  // the grid ends 44 mm above its centre: the top beads are cut off
  o.T_lps_holder = T;
  auto scan = sim::needle_holder_ct(o);
  ASSERT_TRUE(scan);
  std::size_t inside = 0;
  for (const auto& b : scan->beads_lps_mm) inside += b.z() < 44.0 ? 1 : 0;
  ASSERT_LT(inside, 19u);
  ASSERT_GE(inside, 8u);
  auto found = find_holder(scan->ct, o.beads_holder_mm, {});
  ASSERT_TRUE(found) << found.error().message;
  EXPECT_LE(found->match.matched, inside);
  EXPECT_GE(found->match.matched, inside - 1);
  EXPECT_GE(found->outside_volume, 19 - inside);
  bool warned = false;
  for (const auto& w : found->warnings) warned = warned || w.find("partly outside") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_LT((found->match.T_candidates_model.translation() - T.translation()).norm(), 0.15);

  // Wholly inside: no such warning.
  auto whole = sim::needle_holder_ct({});
  ASSERT_TRUE(whole);
  auto fine = find_holder(whole->ct, sim::NeedleHolderCtOptions{}.beads_holder_mm, {});
  ASSERT_TRUE(fine);
  EXPECT_EQ(fine->outside_volume, 0u);
}

TEST(FindHolder, AHolderBuiltOffItsDrawingIsTheSameHolderInEveryScanAndFitsAsLooselyAsItWasBuilt) {
  sim::NeedleHolderCtOptions o;
  o.bead_build_error_mm = 0.2;
  o.build_seed = 5;
  o.seed = 1;
  auto a = sim::needle_holder_ct(o);
  o.seed = 2;  // another scan: other noise and specks, the same holder
  auto b = sim::needle_holder_ct(o);
  o.build_seed = 6;  // another holder
  auto c = sim::needle_holder_ct(o);
  ASSERT_TRUE(a && b && c);
  double off = 0, same = 0, other = 0;
  for (std::size_t j = 0; j < 19; ++j) {
    off += (a->beads_lps_mm[j] - a->T_lps_holder * o.beads_holder_mm[j]).squaredNorm();
    same = std::max(same, (a->beads_lps_mm[j] - b->beads_lps_mm[j]).norm());
    other = std::max(other, (a->beads_lps_mm[j] - c->beads_lps_mm[j]).norm());
  }
  EXPECT_NEAR(std::sqrt(off / 19), 0.2 * std::sqrt(3.0), 0.15) << "3D RMS of a 0.2 mm per-axis error";
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(other, 0.1);
  DetectFiducialsOptions loose;
  loose.tolerance_mm = 1.0;
  auto found = find_holder(a->ct, o.beads_holder_mm, loose);
  ASSERT_TRUE(found) << found.error().message;
  EXPECT_EQ(found->match.matched, 19u);
  EXPECT_GT(found->match.rms_mm, 0.15) << "the fit is as loose as the holder was built";
  o.bead_build_error_mm = -1;
  const auto bad = sim::needle_holder_ct(o);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("build error"), std::string::npos);
}

TEST(DetectFiducials, ATruncatedCtIsAnIoErrorNamingTheFile) {
  TempDir dir;
  NeedleHolderCtTaskOptions o;
  o.out = dir / "holder.nrrd";
  o.model = dir / "beads.txt";
  ASSERT_TRUE(simulate_needle_holder(o));
  io::testing::truncate_to(o.out, 0.6);
  DetectFiducialsOptions d;
  d.ct = o.out;
  d.model = o.model;
  auto r = detect_fiducials(d);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::io);
  EXPECT_NE(r.error().message.find("holder.nrrd"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace ignav::tasks
