// SPDX-License-Identifier: BSD-3-Clause
// Camera calibration by Zhang's method (OpenCV's calibrateCamera inside; Eigen in, Eigen out).
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::calibration {

/// One view of a planar calibration target: its points in the board frame (mm, z = 0) and where
/// they were found in the image (px, OpenCV convention: pixel centres at integers).
struct CalibrationView {
  std::string name;  ///< for reports ("view_03.png")
  std::vector<Eigen::Vector3d> p_board_mm;
  std::vector<Eigen::Vector2d> pixels;
};

struct CameraCalibrationOptions {
  std::size_t min_views = 3;
  std::size_t min_points_per_view = 6;
  int distortion_terms = 5;       ///< 4 (k1 k2 p1 p2), 5 (+ k3) or 8 (rational model)
  bool zero_tangential = false;   ///< fix p1 = p2 = 0
  bool fix_aspect_ratio = false;  ///< fx = fy
};

struct CameraCalibration {
  int image_width = 0;
  int image_height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< px
  std::vector<double> distortion;                   ///< OpenCV order
  double rms_px = 0.0;                              ///< overall reprojection RMS
  std::vector<double> view_rms_px;                  ///< per view, in input order
  std::vector<Rigid3> T_camera_board;               ///< per view
  /// One-sigma uncertainty of fx, fy, cx, cy (px) from the estimate's covariance.
  Eigen::Vector4d sigma_fx_fy_cx_cy_px = Eigen::Vector4d::Zero();
};

/// invalid_argument for too few views or points, mismatched or non-finite points, or a board that
/// is not planar (z != 0); ill_conditioned when the optimisation cannot produce a finite camera
/// (e.g. every view from the same pose).
[[nodiscard]] Result<CameraCalibration> calibrate_camera(std::span<const CalibrationView> views, int image_width,
                                                         int image_height, const CameraCalibrationOptions& options = {});

}  // namespace ignav::calibration
