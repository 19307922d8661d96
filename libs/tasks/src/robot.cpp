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
#include "ignav/registration/paired_point.hpp"
#include "ignav/streaming/robot_client.hpp"

namespace ignav::tasks {

using nlohmann::json;

AxisError axis_error(const Rigid3& T, const Trajectory& path) {
  const Eigen::Vector3d o = T.translation();
  const Eigen::Vector3d u = T.linear().col(2);
  const Eigen::Vector3d d = (path.target_lps_mm - path.entry_lps_mm).normalized();
  const auto off = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d rel = p - o;
    return (rel - rel.dot(u) * u).norm();
  };
  return {std::atan2(u.cross(d).norm(), std::abs(u.dot(d))) * 180 / std::numbers::pi, off(path.target_lps_mm), off(path.entry_lps_mm)};
}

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

json joints_json(const robot::Joints& q) { return json(q); }

json trajectory_json(const Trajectory& t) {
  return {{"label", t.label}, {"entry_lps_mm", io::json_xyz(t.entry_lps_mm)}, {"target_lps_mm", io::json_xyz(t.target_lps_mm)}};
}

json axis_json(const AxisError& e) {
  return {{"angle_deg", e.angle_deg}, {"target_offset_mm", e.target_offset_mm}, {"entry_offset_mm", e.entry_offset_mm}};
}

/// The registration's expected RMS error at `target`, from the matched beads and their FRE.
double predicted_tre(const HolderFound& h, std::span<const Eigen::Vector3d> model, const Eigen::Vector3d& target) {
  std::vector<Eigen::Vector3d> fixed;
  for (std::size_t m = 0; m < model.size(); ++m)
    if (h.match.correspondence[m] >= 0) fixed.push_back(h.match.T_candidates_model * model[m]);
  const double n = static_cast<double>(fixed.size());
  if (n < 3) return std::nan("");
  const double fle = h.match.rms_mm / std::sqrt(std::max(1e-9, 1.0 - 2.0 / n));  // <FRE^2> = (1 - 2/N) <FLE^2>
  auto tre = registration::predict_tre_mm(fixed, std::span(&target, 1), fle);
  return tre ? tre->front() : std::nan("");
}

/// The holder's pose the robot streams, waited for a moment after connecting.
Result<Rigid3> streamed_holder(const streaming::igtl::RobotClient& client, const Endpoint& at) {
  for (int k = 0; k < 100; ++k) {
    if (auto pose = client.holder_pose()) return *pose;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return fail(Errc::timeout, fmt::format("the robot at {}:{} streamed no NeedleHolderToRobot within 1 s", at.host, at.port));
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
  say(fmt::format("detecting the holder's beads in {}", o.fiducials.ct.string()));
  auto found = find_holder(*ct, *model, o.fiducials);
  if (!found) return fail(found.error(), fmt::format("{}: ", o.fiducials.ct.string()));
  if (found->match.ambiguous && !o.accept_ambiguous)
    return fail(Errc::ill_conditioned, fmt::format("the beads' labelling is ambiguous (the best matches {} at {:.3f} mm RMS, another {} at {:.3f} mm): "
                                                   "the robot is not moved on a guess",
                                                   found->match.matched, found->match.rms_mm, found->match.second_best.matched,
                                                   found->match.second_best.rms_mm));
  const double detect_s = since(start);
  say(fmt::format("{} of {} beads matched, {:.3f} mm RMS; connecting to the robot at {}:{}", found->match.matched, model->size(), found->match.rms_mm,
                  o.robot.host, o.robot.port));

  auto connected = streaming::igtl::RobotClient::connect(o.robot.host, o.robot.port);
  if (!connected) return fail(connected.error(), fmt::format("the robot at {}:{}: ", o.robot.host, o.robot.port));
  auto& client = **connected;
  auto before = client.status();
  if (!before) return std::unexpected(before.error());
  if (before->state != robot::RobotState::enabled)
    return fail(Errc::device, fmt::format("the robot is {}: it must be enabled and resting where it was scanned", robot::to_string(before->state)));
  auto scan_pose = streamed_holder(client, o.robot);
  if (!scan_pose) return std::unexpected(scan_pose.error());
  const Rigid3 T_image_holder = found->match.T_candidates_model;
  const Rigid3 T_image_robot = T_image_holder * scan_pose->inverse();
  const Rigid3 T_robot_image = T_image_robot.inverse();
  const Eigen::Vector3d entry_robot = T_robot_image * path->entry_lps_mm, target_robot = T_robot_image * path->target_lps_mm;

  if (auto c = client.request_control(); !c) return std::unexpected(c.error());
  const auto move_start = std::chrono::steady_clock::now();
  say(fmt::format("aligning to '{}'", path->label));
  auto aligned = client.align_to_path(entry_robot, target_robot);
  if (!aligned) {
    (void)client.release_control();
    return std::unexpected(aligned.error());
  }
  auto reached = client.wait_until_reached(aligned->joints, o.reach_tolerance_mm, o.move_timeout);
  if (!reached) {
    (void)client.stop();
    (void)client.release_control();
    return std::unexpected(reached.error());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(60));  // a streamed pose from after the arrival
  auto now_pose = streamed_holder(client, o.robot);
  (void)client.release_control();
  if (!now_pose) return std::unexpected(now_pose.error());
  const double move_s = since(move_start);
  const auto achieved = axis_error(T_image_robot * *now_pose, *path);
  say(fmt::format("reached in {:.1f} s: the axis {:.3f} deg and {:.3f} mm from the path at the target", move_s, achieved.angle_deg,
                  achieved.target_offset_mm));

  json detection = holder_report(*found, model->size());
  for (const char* bulky : {"beads_lps_mm", "expected_error_mm", "correspondence", "unmatched_candidates", "unmatched_model", "T_image_model"})
    detection.erase(bulky);
  return json{{"trajectory", trajectory_json(*path)},
              {"detection", detection},
              {"T_image_holder", io::to_json_row_major(T_image_holder.matrix())},
              {"T_robot_holder_scan", io::to_json_row_major(scan_pose->matrix())},
              {"T_image_robot", io::to_json_row_major(T_image_robot.matrix())},
              {"scan_joints_mm", joints_json(before->joints)},
              {"commanded_joints_mm", joints_json(aligned->joints)},
              {"residual_angle_deg", aligned->residual_angle_deg},
              {"residual_offset_mm", aligned->residual_offset_mm},
              {"reached_joints_mm", joints_json(reached->joints)},
              {"achieved", axis_json(achieved)},
              {"predicted_tre_at_target_mm", predicted_tre(*found, *model, path->target_lps_mm)},
              {"seconds", {{"detect", detect_s}, {"move", move_s}, {"total", since(start)}}}};
}

}  // namespace ignav::tasks
