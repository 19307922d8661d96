// SPDX-License-Identifier: BSD-3-Clause
// Hand-eye calibration, AX = XB: the camera (or tracker marker) rigidly mounted on a robot's
// gripper, from pairs of poses T_base_gripper (the robot) and T_camera_target (the camera seeing a
// fixed target). Each pair of stations (i, j) gives a motion A = G_j^-1 G_i of the gripper and
// B = C_j C_i^-1 of the camera, and X = T_gripper_camera satisfies A X = X B for all of them.
//
// Eight solvers, each written from its paper:
//  - tsai_lenz: modified Rodrigues vectors, rotation then translation by least squares (1989);
//  - park_martin: rotation from the logarithms of the motions, closed form on SO(3) (1994);
//  - horaud_dornaika: unit quaternions, the linear formulation's smallest eigenvector (1995);
//  - chou_kamel: unit quaternions, the homogeneous system solved by SVD (1991);
//  - andreff: rotation and translation together as one linear system (Kronecker form, 2001);
//  - daniilidis: dual quaternions, rotation and translation at once by SVD (1999);
//  - shiu_ahmad: each motion leaves R_X free by one angle about the gripper's axis; the angles and
//    R_X together by linear least squares (1989);
//  - wang: R_X aligns the camera's motion axes, and their cross products, with the gripper's (1992).
// The six that solve rotation first share the least-squares translation (R_A - I) t = R_X t_B - t_A.
// Every solver needs at least two motions with non-parallel rotation axes.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::calibration {

enum class HandEyeMethod { tsai_lenz, park_martin, horaud_dornaika, chou_kamel, andreff, daniilidis, shiu_ahmad, wang };
[[nodiscard]] std::string_view to_string(HandEyeMethod method);
[[nodiscard]] std::vector<HandEyeMethod> all_hand_eye_methods();

struct HandEyeResult {
  Rigid3 T_gripper_camera = Rigid3::Identity();  ///< X
  double rotation_rms_deg = 0.0;                  ///< of angle(A X, X B) over the motions
  double translation_rms_mm = 0.0;                ///< of |t(A X) - t(X B)| over the motions
  std::size_t motions = 0;
};

/// Motions are taken between every pair of stations. invalid_argument for fewer than 3 stations,
/// mismatched counts or bad poses; ill_conditioned when the motions' rotation axes are (nearly)
/// parallel, so that X is not determined.
[[nodiscard]] Result<HandEyeResult> calibrate_hand_eye(std::span<const Rigid3> T_base_gripper,
                                                       std::span<const Rigid3> T_camera_target, HandEyeMethod method);

/// Robot-world and hand-eye together, A_i X = Z B_i, from the stations themselves (no motions):
/// A_i = T_base_gripper, B_i = T_camera_target^-1, X = T_gripper_camera and Z = T_base_target.
/// Rotations from the null vector of the stacked Kronecker system (Shah, "Solving the
/// robot-world/hand-eye calibration problem using the Kronecker product", 2013), projected onto
/// SO(3); then both translations by one least-squares system.
struct RobotWorldHandEye {
  Rigid3 T_gripper_camera = Rigid3::Identity();  ///< X
  Rigid3 T_base_target = Rigid3::Identity();     ///< Z
  double rotation_rms_deg = 0.0;                 ///< of angle(A X, Z B)
  double translation_rms_mm = 0.0;
};
/// invalid_argument for fewer than 3 stations or bad poses; ill_conditioned for rotations about one axis.
[[nodiscard]] Result<RobotWorldHandEye> calibrate_robot_world_hand_eye(std::span<const Rigid3> T_base_gripper,
                                                                       std::span<const Rigid3> T_camera_target);

/// Leave-one-out analysis: for each station, X from the others, and how far the fixed target then
/// lands from where the other stations put it, |t(G_i X C_i) - mean_k t(G_k X C_k)| (mm), as in
/// the robot studies' translational error distributions. Needs at least 4 stations.
[[nodiscard]] Result<std::vector<double>> hand_eye_leave_one_out_mm(std::span<const Rigid3> T_base_gripper,
                                                                   std::span<const Rigid3> T_camera_target, HandEyeMethod method);

}  // namespace ignav::calibration
