// SPDX-License-Identifier: BSD-3-Clause
// Rigid-body maths: validity checks, distances, SO(3)/SE(3) exp/log, conversions, rotation means.
#pragma once

#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// True when the upper-left 3x3 is a rotation (R^T R = I within tol, det > 0) and the last row is
/// (0, 0, 0, 1) within tol. tol is dimensionless (applies to matrix entries).
[[nodiscard]] bool is_rotation(const Eigen::Matrix3d& R, double tol = 1e-6);
[[nodiscard]] bool is_rigid(const Eigen::Matrix4d& T, double tol = 1e-6);

/// Nearest rotation in the Frobenius sense (SVD projection, det forced to +1).
[[nodiscard]] Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& M);

/// A 4x4 that is rigid within tol becomes a Rigid3 with its rotation re-orthonormalised; otherwise
/// an invalid_argument error that reports the orthogonality and determinant found.
[[nodiscard]] Result<Rigid3> to_rigid(const Eigen::Matrix4d& T, double tol = 1e-4);

/// Composition and inverse written for rigid transforms (the inverse uses R^T, not a general inverse).
[[nodiscard]] Rigid3 compose(const Rigid3& T_a_b, const Rigid3& T_b_c);
[[nodiscard]] Rigid3 invert(const Rigid3& T_a_b);

/// ||t_1 - t_2|| in mm.
[[nodiscard]] double translation_distance_mm(const Rigid3& T_1, const Rigid3& T_2);
/// Angle of R_1^T R_2 in [0, pi] rad.
[[nodiscard]] double rotation_angle_rad(const Rigid3& T_1, const Rigid3& T_2);
[[nodiscard]] double rotation_angle_rad(const Eigen::Matrix3d& R);

/// Skew-symmetric matrix: hat(w) * v = w x v.
[[nodiscard]] Eigen::Matrix3d hat(const Eigen::Vector3d& w);

/// SO(3) exponential of a rotation vector (axis * angle, rad) and its logarithm (angle in [0, pi]).
/// Both are accurate near identity (series) and near pi (through the quaternion).
[[nodiscard]] Eigen::Matrix3d so3_exp(const Eigen::Vector3d& omega_rad);
[[nodiscard]] Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

/// SE(3) exponential of a twist xi = (v [mm], omega [rad]) -- translation part first -- and its log.
[[nodiscard]] Rigid3 se3_exp(const Vector6d& xi);
[[nodiscard]] Vector6d se3_log(const Rigid3& T);

/// Quaternions are (w, x, y, z) via Eigen::Quaterniond; the returned one has w >= 0.
[[nodiscard]] Eigen::Quaterniond quaternion_from_rotation(const Eigen::Matrix3d& R);
/// Normalises q; a quaternion of norm below 1e-12 (or non-finite) is an invalid_argument error.
[[nodiscard]] Result<Eigen::Matrix3d> rotation_from_quaternion(const Eigen::Quaterniond& q);

struct AxisAngle {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< unit; arbitrary (x) when angle is 0
  double angle_rad = 0.0;                           ///< in [0, pi]
};
[[nodiscard]] AxisAngle axis_angle_from_rotation(const Eigen::Matrix3d& R);
/// The axis need not be unit; a zero or non-finite axis is an invalid_argument error.
[[nodiscard]] Result<Eigen::Matrix3d> rotation_from_axis_angle(const Eigen::Vector3d& axis,
                                                               double angle_rad);

/// Chordal L2 mean: the rotation nearest (Frobenius) to sum_i w_i R_i (Hartley et al., IJCV 2013).
/// Fails with ill_conditioned when the weighted sum is near rank-deficient (rotations spread so
/// evenly that no mean is defined), invalid_argument for empty input or mismatched weights.
struct RotationMean {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  double smallest_singular_value = 0.0;  ///< of the normalised sum; small means a weak mean
};
[[nodiscard]] Result<RotationMean> mean_rotation(std::span<const Eigen::Matrix3d> rotations,
                                                 std::span<const double> weights = {});

}  // namespace ignav
