// SPDX-License-Identifier: BSD-3-Clause
// Camera intrinsics in OpenCV's FileStorage layout (YAML or JSON): image_width, image_height,
// camera_matrix (3x3 opencv-matrix) and distortion_coefficients (1xN, N in 4, 5, 8, 12, 14).
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::io {

struct CameraIntrinsics {
  int image_width = 0;   ///< px
  int image_height = 0;  ///< px
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< fx 0 cx; 0 fy cy; 0 0 1 (px)
  std::vector<double> distortion;  ///< OpenCV order: k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]]
  std::optional<double> rms_px;    ///< "avg_reprojection_error" when the calibration wrote it
};

/// .yml/.yaml (OpenCV "%YAML:1.0" with !!opencv-matrix) or .json (OpenCV's JSON FileStorage).
/// invalid_argument when K is not a camera matrix (fx, fy > 0, last row 0 0 1), sizes are missing
/// or non-positive, the distortion count is not one OpenCV uses, or a value is NaN/Inf.
[[nodiscard]] Result<CameraIntrinsics> read_camera_intrinsics(const std::filesystem::path& path);
[[nodiscard]] Result<CameraIntrinsics> parse_camera_intrinsics_yaml(std::string_view text);
[[nodiscard]] Result<void> write_camera_intrinsics(const std::filesystem::path& path, const CameraIntrinsics& camera);

}  // namespace ignav::io
