// SPDX-License-Identifier: BSD-3-Clause
// `ignav robot demo`: the needle robot's workflow on its simulated world, unattended or from the
// page. The world: the simulated robot on its OpenIGTLink server (a real port, so that other
// clients can watch), standing on the CT table where sim::robot_on_table says, and a scanner that
// renders the holder's CT at any joints with every distractor. The files the demo works on (the
// CT at home, the bead model, a plan with one reachable path) are written to a folder, as a user's
// would be.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/robot/robot.hpp"
#include "ignav/sim/needle_holder.hpp"
#include "ignav/tasks/options.hpp"
#include "ignav/tasks/robot_workflow.hpp"

namespace ignav::tasks {

struct RobotDemoOptions {
  std::filesystem::path folder;          ///< home.nrrd, beads.txt, plan.mrk.json, reached.nrrd; created if missing
  std::string bind = "127.0.0.1";
  std::uint16_t robot_port = 0;          ///< 0: any free port
  double robot_speed_mm_s = 10.0;
  sim::NeedleHolderCtOptions scene;      ///< the holder's CT (its T_lps_holder is ignored: the robot places it)
  std::function<void(std::string_view)> progress;  ///< a line per stage
};

/// The simulated world the demo runs on.
class RobotDemoWorld {
 public:
  [[nodiscard]] static Result<std::unique_ptr<RobotDemoWorld>> start(const RobotDemoOptions& options);
  ~RobotDemoWorld();
  RobotDemoWorld(const RobotDemoWorld&) = delete;
  RobotDemoWorld& operator=(const RobotDemoWorld&) = delete;

  [[nodiscard]] Endpoint robot() const;
  /// The holder's CT with the robot at q (the scene's noise seed moves on with each scan).
  [[nodiscard]] Result<Volume> scan(const robot::Joints& q);
  /// Where the robot really puts the holder at q (the truth).
  [[nodiscard]] Rigid3 true_holder(const robot::Joints& q) const;
  /// The demo's path: from above the holder, 4 mm beside its axis at home, to a target 75 mm
  /// down the needle, tilted 5 degrees (reachable).
  [[nodiscard]] Trajectory demo_path() const;
  [[nodiscard]] const RobotDemoOptions& options() const;

  struct Impl;

 private:
  explicit RobotDemoWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The files of the demo written into the world's folder (the CT at home, the model, the plan),
/// and the workflow on them, its scanner the world's. The CT is returned in the workflow.
[[nodiscard]] Result<std::unique_ptr<RobotWorkflow>> prepare_robot_demo(RobotDemoWorld& world);

/// Unattended: detect, check, align, wait, rescan, and the report (JSON): robot {host, port},
/// folder, detection {matched, model_points, rms_mm}, path (PathCheck's keys), reached_joints_mm,
/// achieved (through the registration), rescan {matched, rms_mm, achieved}, truth {angle_deg,
/// target_offset_mm} (the robot's true holder against the path), seconds.
[[nodiscard]] Result<nlohmann::json> run_robot_demo(const RobotDemoOptions& options);

}  // namespace ignav::tasks
