// SPDX-License-Identifier: BSD-3-Clause
// The needle-robot workflow, as the page and `ignav robot align` drive it (docs/robot.md):
//   detect   the holder's beads in the CT matched to its model, the robot reached over the network
//            and its holder's pose read: T_image_robot = T_image_holder * T_robot_holder^-1
//   check    a planned path carried into the robot's frame: the joints that put the holder's axis on
//            it, or why no joints can (the joint, or the tilt, and by how much)
//   align    the robot sent along the path, in the background: control taken, AlignToPath, waited
//            for until it rests there, control released; the phase and the holder's live pose in
//            the image are in state() meanwhile
//   rescan   (where a scanner is given: the simulated one) a CT at the pose reached, its beads
//            detected, the axis they show against the path: the error achieved
// Thread-safe: the page's requests come from the server's thread, the move runs on its own.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/robot/needle_robot.hpp"
#include "ignav/robot/robot.hpp"
#include "ignav/tasks/detect.hpp"
#include "ignav/tasks/options.hpp"

namespace ignav::tasks {

/// How far a holder's axis (its z through its origin) is from a path, in the path's frame.
struct AxisError {
  double angle_deg = 0.0;         ///< between the axis and the path
  double target_offset_mm = 0.0;  ///< the target's distance from the axis
  double entry_offset_mm = 0.0;   ///< the entry's distance from the axis
};
[[nodiscard]] AxisError axis_error(const Rigid3& T_frame_holder, const Trajectory& path);
/// {"angle_deg", "target_offset_mm", "entry_offset_mm"}, as every report and the page write it.
[[nodiscard]] nlohmann::json to_json(const AxisError& e);

struct HolderRegistration {
  HolderFound found;
  Rigid3 T_image_holder = Rigid3::Identity();
  Rigid3 T_robot_holder_scan = Rigid3::Identity();  ///< the robot's report when it was registered
  Rigid3 T_image_robot = Rigid3::Identity();
  robot::Joints scan_joints{};
  /// The robot's working region in the image: the box the holder's axis sweeps between the two
  /// stages (each stage point within its travel), 8 corners.
  std::vector<Eigen::Vector3d> workspace_lps_mm;
};

struct PathCheck {
  Trajectory path;
  Eigen::Vector3d entry_robot = Eigen::Vector3d::Zero(), target_robot = Eigen::Vector3d::Zero();
  robot::Alignment alignment;      ///< the joints, whether reachable and why not, the residuals
  double predicted_tre_mm = 0.0;   ///< the registration's expected error at the target
};

struct Rescan {
  robot::Joints joints{};
  Volume ct;  ///< the scan
  HolderFound found;
  AxisError axis;  ///< the detected holder's axis against the path aligned to
};

enum class AlignPhase { idle, aligning, reached, failed };
[[nodiscard]] std::string_view to_string(AlignPhase p) noexcept;

struct RobotWorkflowState {
  std::string address;  ///< HOST:PORT
  bool connected = false;
  std::optional<robot::RobotState> robot_state;
  robot::Joints joints{};
  std::optional<Rigid3> T_image_holder_live;  ///< once registered, where the holder is now
  AlignPhase phase = AlignPhase::idle;
  std::string message;                        ///< what happened last, or why it failed
  std::optional<PathCheck> aligning;          ///< the path of the last align
  std::optional<robot::Joints> commanded;
  std::optional<AxisError> achieved;          ///< the axis reached, through the registration
  double move_seconds = 0.0;
};

struct RobotWorkflowOptions {
  Endpoint robot{"127.0.0.1", 18945};
  DetectFiducialsOptions fiducials;  ///< how to find and match the beads (ct and model are not read)
  bool accept_ambiguous = false;
  double reach_tolerance_mm = 0.01;
  std::chrono::milliseconds move_timeout{60000};
  /// A scanner, for rescan: the CT of the holder at these joints (the simulated one, in the demo).
  std::function<Result<Volume>(const robot::Joints&)> scanner;
};

class RobotWorkflow {
 public:
  RobotWorkflow(Volume ct, std::vector<Eigen::Vector3d> model, RobotWorkflowOptions options);
  ~RobotWorkflow();
  RobotWorkflow(const RobotWorkflow&) = delete;
  RobotWorkflow& operator=(const RobotWorkflow&) = delete;

  /// Detection, matching, the robot's pose: ill_conditioned for an ambiguous labelling unless
  /// accepted; Errc::device for a robot not enabled or moving; the connection's errors.
  [[nodiscard]] Result<HolderRegistration> detect();
  /// invalid_argument before detect or for a degenerate path; an unreachable path is no error
  /// (alignment.reachable false, with the reason).
  [[nodiscard]] Result<PathCheck> check(const Trajectory& path) const;
  /// Starts the move; Errc::device while one runs or where the path is not reachable.
  [[nodiscard]] Result<PathCheck> align(const Trajectory& path);
  /// Blocks until the move started by align ends; the state then.
  RobotWorkflowState wait();
  /// not_found without a scanner; invalid_argument before an align.
  [[nodiscard]] Result<Rescan> rescan();
  [[nodiscard]] RobotWorkflowState state() const;
  [[nodiscard]] const Volume& ct() const;
  [[nodiscard]] const std::vector<Eigen::Vector3d>& model() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::tasks
