// SPDX-License-Identifier: BSD-3-Clause
// Laser-plane calibration: the light plane in the camera's frame from views of a calibration
// board that the stripe crosses. Per view the board's pose (from its image with the laser off)
// gives its plane; each stripe pixel's ray meets that plane at a 3D point on the light plane; the
// points of all views, off-board ones left out, are fitted by a plane robustly (plane.hpp).
// The views must tilt the board: boards all parallel to each other give parallel stripe lines
// whose plane rests on their depths alone, and a board nearly parallel to the light plane gives no
// line at all.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/laser/plane.hpp"
#include "ignav/laser/triangulation.hpp"

namespace ignav::laser {

struct LaserView {
  std::string name;                      ///< for reports
  Rigid3 T_camera_board = Rigid3::Identity();
  std::vector<Eigen::Vector2d> stripe_px;
  /// The board's area in its own frame (mm, z = 0): the stripe's points outside it (by `margin_mm`)
  /// lie on something else and are left out.
  Eigen::Vector2d board_min_mm = Eigen::Vector2d::Constant(-1e9);
  Eigen::Vector2d board_max_mm = Eigen::Vector2d::Constant(1e9);
};

struct LaserPlaneOptions {
  PlaneFitOptions fit;
  double margin_mm = 5;
  std::size_t min_views = 2;
  std::size_t min_points_per_view = 10;
  double min_board_tilt_deg = 5;       ///< the boards' normals must differ by this much, some pair of them
  double min_board_to_plane_deg = 10;  ///< a board within this of the light plane is left out
};

struct LaserPlaneViewReport {
  std::string name;
  std::size_t stripe_points = 0;  ///< pixels given
  std::size_t on_board = 0;       ///< of them, on the board's area
  std::size_t inliers = 0;        ///< of those, in the fitted plane's inliers
  double rms_mm = 0;              ///< of its inliers' distances to the fitted plane
  std::string refused;            ///< why the view was left out (empty: used)
};

struct LaserPlaneCalibration {
  PlaneFit fit;                            ///< the light plane in the camera's frame
  std::vector<LaserPlaneViewReport> views;
  std::size_t views_used = 0;
  double board_tilt_deg = 0;               ///< the largest angle between two used boards' normals
};

/// invalid_argument for bad options or a bad camera; ill_conditioned, saying why, when fewer than
/// min_views views keep min_points_per_view points on the board, when the boards are all within
/// min_board_tilt_deg of parallel, or when the plane fit refuses the points (a line).
[[nodiscard]] Result<LaserPlaneCalibration> calibrate_laser_plane(const CameraModel& camera, std::span<const LaserView> views,
                                                                  const LaserPlaneOptions& options = {});

}  // namespace ignav::laser
