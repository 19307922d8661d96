// SPDX-License-Identifier: BSD-3-Clause
// `ignav calibrate laser-plane`: a line laser's light plane in a camera's frame, from pairs of
// images of a calibration board, one with the laser off and one with it on, paired in natural
// order (board_2 with laser_2, before board_10 with laser_10). Per pair: the board found in the
// laser-off image gives its pose (from the camera calibrated on these same images, or from the
// intrinsics given, by solvePnP); the stripe found in the laser-on image against the laser-off
// one (laser/stripe.hpp) gives its pixels; laser::calibrate_laser_plane does the rest.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/laser/laser_calibration.hpp"
#include "ignav/laser/stripe.hpp"

namespace ignav::tasks {

struct LaserPlaneTaskOptions {
  std::string images;        ///< the board, laser off (a glob or a folder)
  std::string laser_images;  ///< the same poses, laser on
  std::string board;         ///< --board's spelling
  double spacing_mm = 0;     ///< the square's edge or the circles' spacing
  std::filesystem::path intrinsics;  ///< empty: the camera is calibrated from `images` first
  std::filesystem::path out;         ///< the calibration (JSON: the camera and the plane); empty: none
  laser::StripeOptions stripe;
  laser::LaserPlaneOptions plane;
  std::function<void(double)> progress;  ///< the fraction of pairs searched
};

/// JSON: fx, fy, cx, cy, distortion, rms_px (the camera calibration's, or the file's, or null),
/// image_size, camera ("calibrated" or the file), views_used (names), views (per pair: board and
/// laser image, stripe_points, on_board, inliers, rms_mm, refused), plane_camera {normal, d_mm},
/// plane_rms_mm, sigma_normal_deg, sigma_d_mm, stripe_points (the fit's inliers), outliers,
/// board_tilt_deg, calibration (the file written, or empty). invalid_argument for lists of other
/// lengths (naming both), a board spelling refused, images of other sizes; the camera's and the
/// plane's errors, with each refused pair's reason.
[[nodiscard]] Result<nlohmann::json> calibrate_laser_plane_images(const LaserPlaneTaskOptions& options);

/// A laser head's calibration, as calibrate_laser_plane_images writes it.
struct LaserCalibration {
  laser::CameraModel camera;
  int image_width = 0, image_height = 0;
  laser::Plane plane_camera;
};
/// invalid_argument naming the file and the key for anything missing, mistyped, non-finite, a K
/// that is not a camera matrix, a normal that is not a unit vector; the file's own errors.
[[nodiscard]] Result<LaserCalibration> read_laser_calibration(const std::filesystem::path& file);

/// `ignav laser profile`: one image's stripe triangulated on the light plane.
struct LaserProfileOptions {
  std::filesystem::path calibration;
  std::filesystem::path image;
  std::filesystem::path background;  ///< the laser-off image; empty: each column's median
  std::filesystem::path out;         ///< .xyz (camera frame, mm); empty: none
  laser::StripeOptions stripe;
};
/// JSON: points, columns_searched, weak, wide, double_peaks, saturated, missed (rays along the
/// plane), depth_mm {min, max} (z), output. invalid_argument for an image of another size than
/// the calibration's; not_found (with the counts) when there is no stripe.
[[nodiscard]] Result<nlohmann::json> laser_profile(const LaserProfileOptions& options);

}  // namespace ignav::tasks
