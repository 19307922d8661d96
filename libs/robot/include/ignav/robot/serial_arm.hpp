// SPDX-License-Identifier: BSD-3-Clause
// A serial arm of revolute joints in the standard Denavit-Hartenberg convention: link i's frame
// follows from the last by Rz(theta_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i). Forward kinematics
// gives the flange in the base frame (T_base_flange, mm); inverse kinematics finds joints for a
// flange pose by damped least squares (Levenberg-Marquardt on the pose error), from the given seed
// first (a controller's nearest solution) and then from other starts within the limits, the
// converged solution nearest the seed returned. The UR5's published parameters are built in; a
// twin's true parameters may differ from the nominal ones (perturbed).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::robot {

struct DhLink {
  double a_mm = 0;
  double alpha_rad = 0;
  double d_mm = 0;
  double theta_offset_rad = 0;
  double min_rad = -2 * 3.141592653589793;
  double max_rad = 2 * 3.141592653589793;
};

struct SerialArm {
  std::string name;
  std::vector<DhLink> links;
};

/// Universal Robots' UR5: d1 89.159, a2 -425, a3 -392.25, d4 109.15, d5 94.65, d6 82.3 mm; alpha
/// pi/2, 0, 0, pi/2, -pi/2, 0; every joint +-360 degrees.
[[nodiscard]] SerialArm ur5();

/// The flange in the base frame. invalid_argument for a joint count that is not the arm's or a
/// non-finite joint.
[[nodiscard]] Result<Rigid3> forward_kinematics(const SerialArm& arm, std::span<const double> q_rad);

/// The geometric Jacobian at the flange (rows: linear velocity in mm, angular velocity, in the base
/// frame, per radian of each joint).
[[nodiscard]] Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const SerialArm& arm, std::span<const double> q_rad);

/// invalid_argument naming the joint (1-based), its value and its limits, when one is outside.
[[nodiscard]] Result<void> check_arm_limits(const SerialArm& arm, std::span<const double> q_rad);

struct IkOptions {
  int max_iterations = 200;
  double tolerance_mm = 1e-6;
  double tolerance_rad = 1e-9;
  int restarts = 24;  ///< other starts when the seed's does not converge within the limits
  std::uint32_t seed = 1;
};

struct IkSolution {
  std::vector<double> q_rad;
  double position_error_mm = 0;
  double rotation_error_rad = 0;
  int iterations = 0;
};

/// invalid_argument for a non-finite target or a seed of the wrong size; ill_conditioned when no
/// start converges within the limits (the pose is out of reach), naming the distance that was left.
[[nodiscard]] Result<IkSolution> inverse_kinematics(const SerialArm& arm, const Rigid3& T_base_flange, std::span<const double> q_seed,
                                                    const IkOptions& options = {});

/// The arm as built: each link's a and d off by Gaussian length_sd_mm, alpha and the offset by
/// angle_sd_rad (drawn from seed), the limits kept.
[[nodiscard]] SerialArm perturbed(const SerialArm& nominal, double length_sd_mm, double angle_sd_rad, std::uint32_t seed);

}  // namespace ignav::robot
