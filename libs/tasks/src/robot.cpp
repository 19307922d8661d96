// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/robot.hpp"

#include <cmath>
#include <numbers>
#include <thread>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/io/json_values.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/volume_io.hpp"

namespace ignav::tasks {

using nlohmann::json;

Result<Trajectory> pick_trajectory(const Plan& plan, std::string_view label) {
  std::string have;
  for (const auto& t : plan.trajectories) have += (have.empty() ? "" : ", ") + t.label;
  if (label.empty()) {
    if (plan.trajectories.size() == 1) return plan.trajectories.front();
    if (plan.trajectories.empty()) return fail(Errc::invalid_argument, "the plan has no trajectory (an entry and a target): plan one first");
    return fail(Errc::invalid_argument, fmt::format("the plan has {} trajectories ({}): name one", plan.trajectories.size(), have));
  }
  for (const auto& t : plan.trajectories)
    if (t.label == label) return t;
  return fail(Errc::invalid_argument, fmt::format("the plan has no trajectory '{}' (it has: {})", label, have.empty() ? "none" : have));
}

namespace {

json trajectory_json(const Trajectory& t) {
  return {{"label", t.label}, {"entry_lps_mm", io::json_xyz(t.entry_lps_mm)}, {"target_lps_mm", io::json_xyz(t.target_lps_mm)}};
}

}  // namespace

Result<json> align_robot(const RobotAlignOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto say = [&](std::string_view line) {
    if (o.progress) o.progress(line);
  };
  const auto since = [](auto t0) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.plan, ec)) return fail(Errc::not_found, fmt::format("{}: no such plan", o.plan.string()));
  auto plan = io::read_plan(o.plan);
  if (!plan) return std::unexpected(plan.error());
  auto path = pick_trajectory(*plan, o.trajectory);
  if (!path) return fail(path.error(), fmt::format("{}: ", o.plan.string()));
  auto model = io::read_points(o.fiducials.model);
  if (!model) return std::unexpected(model.error());
  auto ct = io::read_volume(o.fiducials.ct);
  if (!ct) return std::unexpected(ct.error());
  say(fmt::format("detecting the holder's beads in {}; the robot at {}:{}", o.fiducials.ct.string(), o.robot.host, o.robot.port));
  RobotWorkflowOptions w;
  w.robot = o.robot;
  w.fiducials = o.fiducials;
  w.accept_ambiguous = o.accept_ambiguous;
  w.reach_tolerance_mm = o.reach_tolerance_mm;
  w.move_timeout = o.move_timeout;
  RobotWorkflow flow(std::move(*ct), *model, w);
  auto registered = flow.detect();
  if (!registered) return fail(registered.error(), fmt::format("{}: ", o.fiducials.ct.string()));
  const double detect_s = since(start);
  say(flow.state().message);
  auto sent = flow.align(*path);
  if (!sent) return std::unexpected(sent.error());
  say(fmt::format("aligning to '{}'", path->label));
  const auto done = flow.wait();
  if (done.phase != AlignPhase::reached) return fail(Errc::device, done.message);
  say(done.message);

  json detection = holder_report(registered->found, model->size());
  for (const char* bulky : {"beads_lps_mm", "expected_error_mm", "correspondence", "unmatched_candidates", "unmatched_model", "T_image_model"})
    detection.erase(bulky);
  return json{{"trajectory", trajectory_json(*path)},
              {"detection", detection},
              {"T_image_holder", io::to_json_row_major(registered->T_image_holder.matrix())},
              {"T_robot_holder_scan", io::to_json_row_major(registered->T_robot_holder_scan.matrix())},
              {"T_image_robot", io::to_json_row_major(registered->T_image_robot.matrix())},
              {"scan_joints_mm", registered->scan_joints},
              {"commanded_joints_mm", done.commanded ? json(*done.commanded) : json(nullptr)},
              {"residual_angle_deg", sent->alignment.residual_angle_rad * 180 / std::numbers::pi},
              {"residual_offset_mm", sent->alignment.residual_offset_mm},
              {"reached_joints_mm", done.joints},
              {"achieved", to_json(*done.achieved)},
              {"predicted_tre_at_target_mm", sent->predicted_tre_mm},
              {"seconds", {{"detect", detect_s}, {"move", done.move_seconds}, {"total", since(start)}}}};
}

}  // namespace ignav::tasks
