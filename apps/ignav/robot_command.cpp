// SPDX-License-Identifier: BSD-3-Clause
// ignav robot serve: the needle robot on the network (streaming/robot_server.hpp, docs/robot.md).
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/sim/simulated_needle_robot.hpp"
#include "ignav/streaming/robot_server.hpp"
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

}  // namespace

void add_robot_command(CLI::App& app, int& exit_code) {
  auto* robot = app.add_subcommand("robot", "the needle robot: serve it on the network");
  robot->require_subcommand(1);
  auto* serve_cmd = robot->add_subcommand("serve", "serve a needle robot over OpenIGTLink with active-client control (docs/robot.md)");
  auto a = std::make_shared<ServeArgs>();
  serve_cmd->add_flag("--sim", a->sim, "the simulated needle robot");
  serve_cmd->add_option("--port", a->port, "the port (0: any free one)")->check(CLI::Range(0, 65535))->capture_default_str();
  serve_cmd->add_option("--bind", a->bind, "the address to serve on (0.0.0.0 for other machines)")->capture_default_str();
  serve_cmd->add_option("--exit-after", a->exit_after_s, "stop after this many seconds (0: at Ctrl-C)")->check(finite_range(0, 1e7))->capture_default_str();
  add_common(*serve_cmd, a->common);
  serve_cmd->callback([a, &exit_code] { exit_code = serve(*a); });
}

}  // namespace ignav::cli
