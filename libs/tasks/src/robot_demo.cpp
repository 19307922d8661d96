// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/robot_demo.hpp"

#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>

#include <fmt/format.h>

#include "ignav/io/json_values.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/sim/simulated_needle_robot.hpp"
#include "ignav/streaming/robot_server.hpp"

namespace ignav::tasks {

using nlohmann::json;

struct RobotDemoWorld::Impl {
  RobotDemoOptions options;
  std::unique_ptr<sim::SimulatedNeedleRobot> robot;
  std::unique_ptr<streaming::igtl::RobotServer> server;
  Rigid3 T_lps_robot = Rigid3::Identity();
  std::mutex scan_mutex;
  std::uint32_t scans = 0;
};

RobotDemoWorld::RobotDemoWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotDemoWorld::~RobotDemoWorld() {
  if (impl_->server) impl_->server->stop();
}

Result<std::unique_ptr<RobotDemoWorld>> RobotDemoWorld::start(const RobotDemoOptions& o) {
  if (o.folder.empty()) return fail(Errc::invalid_argument, "the demo needs a folder for its files");
  if (!(o.robot_speed_mm_s > 0) || !std::isfinite(o.robot_speed_mm_s))
    return fail(Errc::invalid_argument, fmt::format("the robot's speed must be positive, not {} mm/s", o.robot_speed_mm_s));
  std::error_code ec;
  std::filesystem::create_directories(o.folder, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the demo's folder: {}", o.folder.string(), ec.message()));
  auto impl = std::make_unique<Impl>();
  impl->options = o;
  sim::SimulatedNeedleRobotOptions r;
  r.max_speed_mm_s = o.robot_speed_mm_s;
  r.max_accel_mm_s2 = 4 * o.robot_speed_mm_s;
  impl->robot = std::make_unique<sim::SimulatedNeedleRobot>(r);
  if (auto ok = impl->robot->connect(); !ok) return std::unexpected(ok.error());
  if (auto ok = impl->robot->enable(); !ok) return std::unexpected(ok.error());
  streaming::igtl::RobotServerOptions s;
  s.server.port = o.robot_port;
  s.server.bind_address = o.bind;
  auto server = streaming::igtl::RobotServer::start(*impl->robot, s);
  if (!server) return std::unexpected(server.error());
  impl->server = std::move(*server);
  impl->T_lps_robot = sim::robot_on_table(o.scene, impl->robot->geometry());
  return std::unique_ptr<RobotDemoWorld>(new RobotDemoWorld(std::move(impl)));
}

Endpoint RobotDemoWorld::robot() const {
  return {impl_->options.bind == "0.0.0.0" ? std::string("127.0.0.1") : impl_->options.bind, impl_->server->port()};
}

Rigid3 RobotDemoWorld::true_holder(const robot::Joints& q) const { return impl_->T_lps_robot * robot::holder_pose(impl_->robot->geometry(), q); }

Result<Volume> RobotDemoWorld::scan(const robot::Joints& q) {
  sim::NeedleHolderCtOptions scene = impl_->options.scene;
  {
    std::lock_guard lock(impl_->scan_mutex);
    scene.seed = impl_->options.scene.seed + 17 * impl_->scans++;
  }
  scene.T_lps_holder = true_holder(q);
  auto ct = sim::needle_holder_ct(scene);
  if (!ct) return std::unexpected(ct.error());
  return std::move(ct->ct);
}

Trajectory RobotDemoWorld::demo_path() const {
  const Rigid3 home = true_holder({0, 0, 0, 0});
  const double tilt = 5.0 * std::numbers::pi / 180;
  const Eigen::Vector3d down(0, std::sin(tilt), -std::cos(tilt));  // the needle's way, in the holder's frame
  const Eigen::Vector3d beside(4, 0, 0);
  return {"Demo", home * Eigen::Vector3d(beside - 30 * down), home * Eigen::Vector3d(beside + 40 * down)};
}

const RobotDemoOptions& RobotDemoWorld::options() const { return impl_->options; }

Result<std::unique_ptr<RobotWorkflow>> prepare_robot_demo(RobotDemoWorld& world) {
  const auto& o = world.options();
  const auto say = [&](std::string_view line) {
    if (o.progress) o.progress(line);
  };
  say("scanning the holder with the robot at home");
  auto home = world.scan({0, 0, 0, 0});
  if (!home) return std::unexpected(home.error());
  if (auto ok = io::write_volume(o.folder / "home.nrrd", *home); !ok) return std::unexpected(ok.error());
  if (auto ok = io::write_xyz(o.folder / "beads.txt", o.scene.beads_holder_mm); !ok) return std::unexpected(ok.error());
  if (auto ok = io::write_plan(o.folder / "plan.mrk.json", Plan{{}, {}, {world.demo_path()}}); !ok) return std::unexpected(ok.error());
  RobotWorkflowOptions w;
  w.robot = world.robot();
  w.scanner = [&world](const robot::Joints& q) { return world.scan(q); };
  return std::make_unique<RobotWorkflow>(std::move(*home), o.scene.beads_holder_mm, w);
}

Result<json> run_robot_demo(const RobotDemoOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto say = [&](std::string_view line) {
    if (o.progress) o.progress(line);
  };
  auto world = RobotDemoWorld::start(o);
  if (!world) return std::unexpected(world.error());
  auto flow = prepare_robot_demo(**world);
  if (!flow) return std::unexpected(flow.error());
  auto registered = (*flow)->detect();
  if (!registered) return std::unexpected(registered.error());
  say((*flow)->state().message);
  const Trajectory path = (*world)->demo_path();
  auto sent = (*flow)->align(path);
  if (!sent) return std::unexpected(sent.error());
  say(fmt::format("aligning to '{}': joints ({:.2f}, {:.2f}, {:.2f}, {:.2f}) mm", path.label, sent->alignment.joints[0], sent->alignment.joints[1],
                  sent->alignment.joints[2], sent->alignment.joints[3]));
  const auto done = (*flow)->wait();
  if (done.phase != AlignPhase::reached) return fail(Errc::device, done.message);
  say(done.message);
  say("scanning again at the pose reached");
  auto again = (*flow)->rescan();
  if (!again) return std::unexpected(again.error());
  if (auto ok = io::write_volume(o.folder / "reached.nrrd", again->ct); !ok) return std::unexpected(ok.error());
  const auto truth = axis_error((*world)->true_holder(again->joints), path);
  say(fmt::format("the rescan shows the axis {:.3f} deg and {:.3f} mm from the path at the target (truth: {:.3f} deg, {:.3f} mm)",
                  again->axis.angle_deg, again->axis.target_offset_mm, truth.angle_deg, truth.target_offset_mm));
  const auto& m = registered->found.match;
  return json{{"robot", {{"host", (*world)->robot().host}, {"port", (*world)->robot().port}}},
              {"folder", o.folder.string()},
              {"detection", {{"matched", m.matched}, {"model_points", o.scene.beads_holder_mm.size()}, {"rms_mm", m.rms_mm}}},
              {"path",
               {{"label", path.label},
                {"entry_lps_mm", io::json_xyz(path.entry_lps_mm)},
                {"target_lps_mm", io::json_xyz(path.target_lps_mm)},
                {"joints_mm", sent->alignment.joints},
                {"predicted_tre_mm", sent->predicted_tre_mm}}},
              {"reached_joints_mm", again->joints},
              {"achieved", to_json(*done.achieved)},
              {"rescan", {{"matched", again->found.match.matched}, {"rms_mm", again->found.match.rms_mm}, {"achieved", to_json(again->axis)}}},
              {"truth", to_json(truth)},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

}  // namespace ignav::tasks
