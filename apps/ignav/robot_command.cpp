// SPDX-License-Identifier: BSD-3-Clause
// ignav robot serve: the needle robot on the network (streaming/robot_server.hpp, docs/robot.md).
// ignav robot align: detect, register, command, wait, report (tasks/robot.hpp).
// ignav robot page: the same in the browser, on the planner's page (viewer/robot_page.hpp).
// ignav robot demo: all of it on the simulated robot and CT, unattended or from the page.
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/sim/simulated_needle_robot.hpp"
#include "ignav/streaming/robot_server.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/tasks/robot.hpp"
#include "ignav/tasks/robot_demo.hpp"
#include "ignav/viewer/planning_page.hpp"
#include "ignav/viewer/robot_page.hpp"
#include "viewer.hpp"

namespace ignav::cli {
namespace {

struct ServeArgs {
  bool sim = false;
  int port = streaming::igtl::kRobotPort;
  std::string bind = "127.0.0.1";
  double exit_after_s = 0;
  Common common;
};

int serve(const ServeArgs& a) {
  if (!a.sim) return report("robot serve", {Errc::invalid_argument, "only the simulated robot is built in: pass --sim"});
  sim::SimulatedNeedleRobot robot;
  if (auto ok = robot.connect(); !ok) return report("robot serve", ok.error());
  if (auto ok = robot.enable(); !ok) return report("robot serve", ok.error());
  streaming::igtl::RobotServerOptions o;
  o.server.port = static_cast<std::uint16_t>(a.port);
  o.server.bind_address = a.bind;
  const bool quiet = a.common.quiet;
  auto server = streaming::igtl::RobotServer::start(robot, o, [quiet](const streaming::igtl::ConnectionEvent& e) {
    if (quiet) return;
    if (e.kind == streaming::igtl::ConnectionEvent::Kind::connected) fmt::print(stderr, "robot: client {} connected from {}\n", e.client, e.peer);
    if (e.kind == streaming::igtl::ConnectionEvent::Kind::closed) fmt::print(stderr, "robot: client {} left: {}\n", e.client, e.reason);
  });
  if (!server) return report("robot serve", server.error());
  if (a.common.json) {
    print_json({{"port", (*server)->port()}, {"bind", a.bind}, {"robot", "simulated needle robot"}});
  } else {
    fmt::print("needle robot (simulated) on {}:{}: OpenIGTLink COMMANDs RequestControl, MoveJoints, AlignToPath, Stop, ... (docs/robot.md)\n"
               "Press Ctrl-C to stop.\n",
               a.bind, (*server)->port());
  }
  std::fflush(stdout);
  run_until_stopped(a.exit_after_s);
  (*server)->stop();
  return kOk;
}

struct AlignArgs : tasks::RobotAlignOptions {
  std::string robot_at = "127.0.0.1:18945";
  double timeout_s = 60;
  Common common;
};

void print_alignment(const nlohmann::json& r) {
  const auto& d = r["detection"];
  const auto& a = r["achieved"];
  fmt::print("{} of {} beads matched ({:.3f} mm RMS); the robot aligned to '{}' in {:.1f} s\n", d["matched"].get<std::size_t>(),
             d["model_points"].get<std::size_t>(), d["rms_mm"].get<double>(), r["trajectory"]["label"].get<std::string>(),
             r["seconds"]["move"].get<double>());
  const auto& q = r["reached_joints_mm"];
  fmt::print("joints x1 {:.3f}, y1 {:.3f}, x2 {:.3f}, y2 {:.3f} mm\n", q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
  fmt::print("the holder's axis: {:.3f} deg from the path, {:.3f} mm from the target, {:.3f} mm from the entry; expected registration error at "
             "the target {:.3f} mm\n",
             a["angle_deg"].get<double>(), a["target_offset_mm"].get<double>(), a["entry_offset_mm"].get<double>(),
             r["predicted_tre_at_target_mm"].get<double>());
  for (const auto& w : d["warnings"]) fmt::print("warning: {}\n", w.get<std::string>());
}

void add_align(CLI::App& robot_cmd, int& exit_code) {
  auto* cmd = robot_cmd.add_subcommand("align", "align the needle robot's holder to a planned path: detect its beads in a CT, register, command, wait");
  auto a = std::make_shared<AlignArgs>();
  cmd->add_option("--ct", a->fiducials.ct, "the CT of the holder, the robot resting where it was scanned")->required();
  cmd->add_option("--model", a->fiducials.model, "the beads in the holder's frame: x y z text or Slicer markups (mm)")->required();
  cmd->add_option("--plan", a->plan, "Slicer markups with the entry -> target trajectory (image LPS)")->required();
  cmd->add_option("--trajectory", a->trajectory, "the trajectory's label (default: the plan's only one)");
  cmd->add_option("--robot", a->robot_at, "the robot's server, HOST:PORT")->capture_default_str();
  cmd->add_option("--diameter-mm", a->fiducials.detection.diameter_mm, "the beads' diameter")->check(finite_range(0, 50, true))->capture_default_str();
  cmd->add_option("--tolerance-mm", a->fiducials.tolerance_mm, "how far a bead may lie from where the match puts it")->check(finite_range(0, 20, true))->capture_default_str();
  cmd->add_option("--timeout", a->timeout_s, "seconds the move may take")->check(finite_range(0, 3600, true))->capture_default_str();
  cmd->add_flag("--accept-ambiguous", a->accept_ambiguous, "move even where two labellings of the beads fit about as well");
  add_common(*cmd, a->common);
  cmd->footer("Example:\n  ignav robot serve --sim &\n  ignav sim needle-holder-ct --robot 127.0.0.1:18945 -o holder.nrrd --model beads.txt\n"
              "  ignav robot align --ct holder.nrrd --model beads.txt --plan path.mrk.json");
  cmd->callback([a, &exit_code] {
    auto at = tasks::parse_endpoint(a->robot_at, "--robot");
    if (!at) {
      exit_code = report("robot align", at.error());
      return;
    }
    a->robot = *at;
    a->move_timeout = std::chrono::milliseconds(static_cast<long long>(a->timeout_s * 1000));
    const bool talk = !a->common.json && !a->common.quiet;
    a->progress = [talk](std::string_view line) {
      if (talk) fmt::print(stderr, "{}\n", line);
    };
    conclude("robot align", tasks::align_robot(*a), a->common, exit_code, print_alignment);
  });
}

/// The planner's page with the robot's routes on a workflow, served until Ctrl-C.
int serve_robot_page(std::string_view command, tasks::RobotWorkflow& flow, const std::string& name, const std::filesystem::path& plan,
                     const ViewerOptions& viewer_options, const Common& common, nlohmann::json extra) {
  auto page = viewer::PlanningPage::create(flow.ct(), name, plan, viewer_options.max_view_voxels);
  if (!page) return report(command, page.error());
  const sim::NeedleHolderCtOptions holder;  // the holder's drawn size
  auto routes = (*page)->routes("robot", {{"robot", {{"address", flow.state().address}}}});
  for (auto& r : viewer::robot_routes(flow, holder.holder_radius_mm, holder.holder_length_mm)) routes.push_back(std::move(r));
  extra["plan_path"] = (*page)->plan_path().string();
  return serve_page(command, viewer_options, std::move(routes), common, extra, "needle robot",
                    fmt::format("(CT {}, plan {}, robot {})", name, (*page)->plan_path().string(), flow.state().address));
}

struct PageArgs {
  std::filesystem::path ct, model, plan = "plan.mrk.json";
  std::string robot_at = "127.0.0.1:18945";
  ViewerOptions viewer;
  Common common;
};

void add_page(CLI::App& robot_cmd, int& exit_code) {
  auto* cmd = robot_cmd.add_subcommand("page", "the needle robot's workflow in the browser: detect, plan, check the reach, align, watch it move");
  auto a = std::make_shared<PageArgs>();
  cmd->add_option("--ct", a->ct, "the CT of the holder, the robot resting where it was scanned")->required();
  cmd->add_option("--model", a->model, "the beads in the holder's frame: x y z text or Slicer markups (mm)")->required();
  cmd->add_option("--plan", a->plan, "the plan (.mrk.json), read if it exists and written on save")->capture_default_str();
  cmd->add_option("--robot", a->robot_at, "the robot's server, HOST:PORT")->capture_default_str();
  add_viewer_options(*cmd, a->viewer);
  add_common(*cmd, a->common);
  cmd->callback([a, &exit_code] {
    auto at = tasks::parse_endpoint(a->robot_at, "--robot");
    if (!at) return void(exit_code = report("robot page", at.error()));
    auto model = io::read_points(a->model);
    if (!model) return void(exit_code = report("robot page", model.error()));
    auto ct = io::read_volume(a->ct);
    if (!ct) return void(exit_code = report("robot page", ct.error()));
    tasks::RobotWorkflowOptions w;
    w.robot = *at;
    tasks::RobotWorkflow flow(std::move(*ct), std::move(*model), w);
    exit_code = serve_robot_page("robot page", flow, a->ct.filename().string(), a->plan, a->viewer, a->common, nlohmann::json::object());
  });
}

struct DemoArgs : tasks::RobotDemoOptions {
  bool unattended = false;
  ViewerOptions viewer;
  Common common;
};

void print_demo(const nlohmann::json& r) {
  const auto& rescan = r["rescan"]["achieved"];
  const auto& truth = r["truth"];
  fmt::print("{} of {} beads matched ({:.3f} mm RMS); the robot aligned to '{}'; the rescan shows the axis {:.3f} deg and {:.3f} mm from the "
             "path at the target (truth {:.3f} deg, {:.3f} mm); {:.1f} s; files in {}\n",
             r["detection"]["matched"].get<int>(), r["detection"]["model_points"].get<int>(), r["detection"]["rms_mm"].get<double>(),
             r["path"]["label"].get<std::string>(), rescan["angle_deg"].get<double>(), rescan["target_offset_mm"].get<double>(),
             truth["angle_deg"].get<double>(), truth["target_offset_mm"].get<double>(), r["seconds"].get<double>(), r["folder"].get<std::string>());
}

int run_demo(DemoArgs& a) {
  const bool talk = !a.common.json && !a.common.quiet;
  a.progress = [talk](std::string_view line) {
    if (talk) fmt::print(stderr, "{}\n", line);
  };
  if (a.unattended) {
    int code = kOk;
    conclude("robot demo", tasks::run_robot_demo(a), a.common, code, print_demo);
    return code;
  }
  auto world = tasks::RobotDemoWorld::start(a);
  if (!world) return report("robot demo", world.error());
  auto flow = tasks::prepare_robot_demo(**world);
  if (!flow) return report("robot demo", flow.error());
  const auto robot = (*world)->robot();
  return serve_robot_page("robot demo", **flow, "home.nrrd", a.folder / "plan.mrk.json", a.viewer, a.common,
                          {{"robot", fmt::format("{}:{}", robot.host, robot.port)}, {"folder", a.folder.string()}});
}

void add_demo(CLI::App& robot_cmd, int& exit_code) {
  auto* cmd = robot_cmd.add_subcommand("demo", "the needle robot end to end on the simulated robot and CT: from the page, or --unattended");
  auto a = std::make_shared<DemoArgs>();
  a->folder = "robot-demo";
  cmd->add_option("--folder", a->folder, "where the CTs, the bead model and the plan are written")->capture_default_str();
  cmd->add_flag("--unattended", a->unattended, "detect, align, rescan and report, without the page");
  cmd->add_option("--robot-port", a->robot_port, "the simulated robot's OpenIGTLink port (0: any free one)")->capture_default_str();
  cmd->add_option("--speed", a->robot_speed_mm_s, "the robot's joint speed, mm/s")->check(finite_range(0.1, 1000))->capture_default_str();
  add_viewer_options(*cmd, a->viewer);
  add_common(*cmd, a->common);
  cmd->callback([a, &exit_code] { exit_code = run_demo(*a); });
}

}  // namespace

void add_robot_command(CLI::App& app, int& exit_code) {
  auto* robot = app.add_subcommand("robot", "the needle robot: serve it, align it to a plan, in the browser too, and its demo");
  robot->require_subcommand(1);
  auto* serve_cmd = robot->add_subcommand("serve", "serve a needle robot over OpenIGTLink with active-client control (docs/robot.md)");
  auto a = std::make_shared<ServeArgs>();
  serve_cmd->add_flag("--sim", a->sim, "the simulated needle robot");
  serve_cmd->add_option("--port", a->port, "the port (0: any free one)")->check(CLI::Range(0, 65535))->capture_default_str();
  serve_cmd->add_option("--bind", a->bind, "the address to serve on (0.0.0.0 for other machines)")->capture_default_str();
  serve_cmd->add_option("--exit-after", a->exit_after_s, "stop after this many seconds (0: at Ctrl-C)")->check(finite_range(0, 1e7))->capture_default_str();
  add_common(*serve_cmd, a->common);
  serve_cmd->callback([a, &exit_code] { exit_code = serve(*a); });
  add_align(*robot, exit_code);
  add_page(*robot, exit_code);
  add_demo(*robot, exit_code);
}

}  // namespace ignav::cli
