// SPDX-License-Identifier: BSD-3-Clause
// A simulated line laser for the simulated camera: the light sheet (a plane in the camera's frame
// with a Gaussian thickness profile) falling on printed sheets (a calibration board, a target), as
// the camera sees it: per pixel, the nearest sheet its ray meets (2 x 2 rays a pixel near the
// stripe), the light there the laser's peak times the sheet's whiteness (so the stripe dims over
// a board's black circles) times exp(-s^2 / (2 sd^2)), s the point's distance to the light plane,
// and per pixel times 1 + speckle N(0, 1) (the laser's speckle, uncorrelated between pixels here),
// added to the image with the laser off.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "ignav/core/result.hpp"
#include "ignav/laser/plane.hpp"
#include "ignav/laser/triangulation.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::sim {

struct LineLaserOptions {
  laser::Plane plane_camera;  ///< the light plane, camera frame (mm)
  double sheet_sd_mm = 0.3;   ///< the sheet's thickness profile (standard deviation) at the target
  double peak = 120;          ///< grey levels on a white surface at the sheet's centre
  double speckle = 0.1;       ///< the speckle's contrast (standard deviation, relative)
  double noise_sigma = 1.0;   ///< sensor noise added with the light, grey levels
  std::uint32_t seed = 1;
};

/// The line laser from a point (the camera frame) aimed along `towards`, its sheet spread along
/// `spread` (both directions in the camera frame): the plane through the point containing both.
[[nodiscard]] laser::Plane light_plane(const Eigen::Vector3d& source, const Eigen::Vector3d& towards, const Eigen::Vector3d& spread);

/// Draws the laser's light for one camera (its pixels' rays undistorted once).
class LineLaserRenderer {
 public:
  /// The camera's errors (laser::pixel_rays).
  [[nodiscard]] static Result<LineLaserRenderer> create(const PinholeCamera& camera);
  /// `laser_off` (8-bit grey, the camera's size) with the laser's light added, the sheets at their
  /// T_world_sheet taken as T_camera_sheet. invalid_argument for an image of another size or type,
  /// a plane without a unit normal, a non-positive sheet thickness.
  [[nodiscard]] Result<cv::Mat> render(const cv::Mat& laser_off, const std::vector<PrintedSheet>& sheets, const LineLaserOptions& options) const;

 private:
  PinholeCamera camera_;
  laser::CameraModel model_;
  std::vector<Eigen::Vector3d> rays_;  ///< per pixel centre, row by row
};

}  // namespace ignav::sim
