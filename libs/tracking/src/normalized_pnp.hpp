// SPDX-License-Identifier: BSD-3-Clause
// Pose refinement on undistorted, normalised image points (x/z, y/z): the corners are undistorted
// once per frame, and every candidate pose of every tool is then scored and refined with a pinhole
// model in a few microseconds, instead of re-projecting through the distortion model per call.
#pragma once

#include <span>

#include <Eigen/Core>

#include "ignav/core/rigid.hpp"

namespace ignav::tracking::detail {

struct NormalizedPose {
  Rigid3 T_camera_object = Rigid3::Identity();
  double rms = 0;  ///< RMS residual on the normalised plane (multiply by the focal length for px)
  int iterations = 0;
};

/// RMS residual of a pose on the normalised plane; +inf when a point is at or behind the camera.
[[nodiscard]] double normalized_rms(const Rigid3& T_camera_object, std::span<const Eigen::Vector3d> object,
                                    std::span<const Eigen::Vector2d> normalized);

/// Levenberg-Marquardt over the pose (rotation as a left perturbation) minimising the residuals on
/// the normalised plane, from `start`; stops when a step moves less than 1e-9 or lowers the cost
/// by less than a part in 1e12, or after 30 steps.
[[nodiscard]] NormalizedPose refine_normalized(const Rigid3& start, std::span<const Eigen::Vector3d> object,
                                               std::span<const Eigen::Vector2d> normalized);

}  // namespace ignav::tracking::detail
