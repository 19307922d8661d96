// SPDX-License-Identifier: BSD-3-Clause
// A camera's pixels as rays, and laser-stripe pixels as 3D points on the light plane: the pixel
// undistorted exactly (OpenCV's distortion model inverted by iteration until the point reprojects
// to its pixel within 1e-6 px), its ray met with the plane.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/laser/plane.hpp"

namespace ignav::laser {

/// Pinhole intrinsics with OpenCV's distortion (k1 k2 p1 p2 [k3 [k4 k5 k6]]), camera frame x
/// right, y down, z forward (mm).
struct CameraModel {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::vector<double> distortion;
};

/// Each pixel's ray direction (x, y, 1) in the camera frame. invalid_argument for a K that is not
/// a camera matrix, a distortion of another length than 0, 4, 5 or 8, non-finite pixels;
/// ill_conditioned, naming the pixel, where the iteration does not reproject within 1e-6 px
/// (a distortion too strong to invert there).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> pixel_rays(const CameraModel& camera, std::span<const Eigen::Vector2d> pixels);

/// The distorted pixel of a point in the camera frame (z > 0).
[[nodiscard]] Eigen::Vector2d project(const CameraModel& camera, const Eigen::Vector3d& p_camera);

/// The rays' points on the plane (camera frame). Where a ray runs within 1 degree of the plane or
/// meets it behind the camera, the point is left out and counted in `missed`.
struct Triangulated {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::size_t> source;  ///< per point, the index of its pixel
  std::size_t missed = 0;
};
[[nodiscard]] Result<Triangulated> triangulate(const CameraModel& camera, const Plane& plane_camera, std::span<const Eigen::Vector2d> pixels);

}  // namespace ignav::laser
