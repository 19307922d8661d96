// SPDX-License-Identifier: BSD-3-Clause
// Finding printed patterns in images: ArUco markers and checkerboard corners (OpenCV 4.6).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ignav/core/result.hpp"
#include "ignav/tracking/marker_tracker.hpp"

namespace ignav::tracking {

struct MarkerDetectionOptions {
  /// Sub-pixel refinement of each marker's corners, with a window that stays inside one of its cells.
  bool refine_corners = true;
};

/// Every marker of `dictionary` in an 8-bit grey or colour image. invalid_argument for an unknown
/// dictionary or an empty or non-8-bit image.
[[nodiscard]] Result<std::vector<MarkerObservation>> detect_markers(const cv::Mat& image, const std::string& dictionary,
                                                                   const MarkerDetectionOptions& options = {});

/// The inner corners of a checkerboard with `inner_cols` x `inner_rows` of them, refined to
/// sub-pixel accuracy, in OpenCV's order (row by row). not_found when the board is not (fully) seen.
[[nodiscard]] Result<std::vector<Eigen::Vector2d>> detect_checkerboard(const cv::Mat& image, int inner_cols, int inner_rows);

}  // namespace ignav::tracking
