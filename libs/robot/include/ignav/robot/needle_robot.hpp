// SPDX-License-Identifier: BSD-3-Clause
// The 4-DOF needle robot's kinematics (docs/robot.md): two parallel stages, one above the other,
// each moving in x and y; the needle holder's axis passes through a point on each stage. Joints
// q = (x1, y1, x2, y2), mm: the lower stage's point at (x1, y1, z_lower), the upper's at
// (x2, y2, z_upper), in the robot frame ("Robot": z up through the stages, x and y along the
// stages' travel, origin at the lower stage's home point).
//
// The holder frame ("NeedleHolder"): its z along the axis from the lower stage point up through the
// upper one, its origin where the axis is `holder_offset_mm` higher than the lower stage, its x the
// robot's x made perpendicular to the axis (the holder does not roll). The needle advances along -z.
//
// Limits: each joint within +-travel_mm of home; the axis within max_tilt_rad of the robot's z.
// A command outside them is refused with the joint (or the tilt) and by how much, and the nearest
// allowed command is given: the joints clamped, then the tilt brought within its limit about the
// axis's midpoint.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::robot {

using Joints = std::array<double, 4>;  ///< x1, y1 (lower stage), x2, y2 (upper stage), mm

struct NeedleRobotGeometry {
  double z_lower_mm = 0.0;
  double z_upper_mm = 60.0;
  double holder_offset_mm = 90.0;  ///< the holder's origin, this much higher than the lower stage
  double travel_mm = 19.0;         ///< each joint, either way from home
  double max_tilt_rad = 30.0 * 3.14159265358979323846 / 180.0;
};

[[nodiscard]] std::string_view joint_name(std::size_t joint) noexcept;  ///< "x1", "y1", "x2", "y2"

/// The holder's pose in the robot frame.
[[nodiscard]] Rigid3 holder_pose(const NeedleRobotGeometry& g, const Joints& q);

/// Why a command is outside the limits, and the nearest one inside them.
struct LimitCheck {
  bool within = true;
  std::string reason;  ///< e.g. "x2 is 23.5 mm, 4.5 mm beyond its 19 mm travel"; empty when within
  Joints nearest{};    ///< the command itself when within
};
[[nodiscard]] LimitCheck check_limits(const NeedleRobotGeometry& g, const Joints& q);

/// The joints that put the holder's axis on the line from `entry` to `target` (robot frame, mm).
struct Alignment {
  Joints joints{};
  bool reachable = false;
  std::string reason;            ///< why not, naming the joint or the tilt and by how much
  double residual_angle_rad = 0.0;  ///< of the axis the command reaches (the nearest allowed when not reachable)
  double residual_offset_mm = 0.0;  ///< the target's distance from that axis
};
/// invalid_argument for non-finite points, an entry on the target, or a path that lies across the
/// stages (perpendicular to the robot's z: no axis through both stages can follow it).
[[nodiscard]] Result<Alignment> align_to_path(const NeedleRobotGeometry& g, const Eigen::Vector3d& entry_robot, const Eigen::Vector3d& target_robot);

}  // namespace ignav::robot
