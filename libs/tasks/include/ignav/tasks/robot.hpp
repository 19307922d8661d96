// SPDX-License-Identifier: BSD-3-Clause
// `ignav robot align`: the needle robot aligned to a planned path from a CT of its holder, end to
// end (docs/robot.md). The holder's beads are found and matched to its model (detect.hpp), which
// gives T_image_holder; the robot reports where its holder is (T_robot_holder, streamed), so
//   T_image_robot = T_image_holder * T_robot_holder^-1,
// the path goes into the robot's frame, the robot is sent along it (AlignToPath: the server checks
// the limits and names the joint that a path needs beyond them), the command waits until the robot
// rests there, and the holder's pose then, carried back into the image, shows how well the axis
// holds the path.
//
// The robot must rest where it was scanned: the registration uses its pose at the time of the
// command, and a robot that is moving is refused.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/tasks/detect.hpp"
#include "ignav/tasks/options.hpp"
#include "ignav/tasks/robot_workflow.hpp"

namespace ignav::tasks {

/// The trajectory labelled `label` (empty: the plan's only one); the error names what the plan has.
[[nodiscard]] Result<Trajectory> pick_trajectory(const Plan& plan, std::string_view label);

struct RobotAlignOptions {
  DetectFiducialsOptions fiducials;  ///< the CT, the model and how to find the beads
  std::filesystem::path plan;        ///< Slicer markups with an entry -> target trajectory
  std::string trajectory;            ///< its label; empty: the plan's only one
  Endpoint robot{"127.0.0.1", 18945};
  double reach_tolerance_mm = 0.01;  ///< every joint, at rest
  std::chrono::milliseconds move_timeout{60000};
  bool accept_ambiguous = false;     ///< move even where the model's labelling is ambiguous
  std::function<void(std::string_view)> progress;  ///< a line per stage
};

/// The report (JSON): trajectory, detection (matched, model_points, rms_mm, second_best, ambiguous,
/// warnings), T_image_holder, T_robot_holder_scan, T_image_robot, scan_joints_mm,
/// commanded_joints_mm, residual_angle_deg and residual_offset_mm (of the command, as the robot
/// computed them), reached_joints_mm, achieved (the axis reached, carried into the image, against the
/// path: angle_deg, target_offset_mm, entry_offset_mm), predicted_tre_at_target_mm (the
/// registration's expected error at the target, from the beads' FRE), seconds {detect, move,
/// total}. Errors: those of detect_fiducials; ill_conditioned for an ambiguous labelling (unless
/// accepted); invalid_argument for a plan without the trajectory; Errc::device when the robot
/// refuses (the reason: the joint and by how much), is moving, faults, or stops short; the
/// connection's errors, naming the robot's address.
[[nodiscard]] Result<nlohmann::json> align_robot(const RobotAlignOptions& options);

}  // namespace ignav::tasks
