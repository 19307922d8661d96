// SPDX-License-Identifier: BSD-3-Clause
// Checking a camera calibration as the teaching system does: a second printed pattern with known
// metric properties (CheckPattern: two markers, each marker's corners a local frame, at a
// known distance and relative orientation) is seen through the calibrated camera, and the distance
// and angle between the two frames are compared with the print. A calibration that reprojects its
// own board well can still measure badly elsewhere; this says so, with a verdict.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/io/camera_io.hpp"

namespace ignav::tracking {

/// The calibration check pattern: two ArUco markers on one sheet, each marker's four corners a
/// local frame. Marker A (id_a) sits at x = -distance/2, marker B (id_b) at x = +distance/2, turned
/// 90 degrees counter-clockwise in the plane of the paper; a white margin of one marker around
/// both. Ground-truth points: both markers' corners, ids marker_id * 4 + k (OpenCV's order).
struct CheckPattern {
  std::string dictionary = "DICT_4X4_50";
  int id_a = 40;
  int id_b = 41;
  double marker_mm = 40.0;
  double distance_mm = 120.0;  ///< between the markers' centres
  /// T_a_b as printed: B's frame in A's.
  [[nodiscard]] Rigid3 T_a_b() const;
};

struct CheckView {
  std::string name;
  double distance_mm = 0.0;        ///< measured between the two markers' centres
  double distance_error_mm = 0.0;  ///< measured - printed
  double angle_error_deg = 0.0;    ///< rotation between the measured and the printed relative orientation
  double rms_px = 0.0;             ///< reprojection RMS of the two markers' corners
};

/// One image: both markers must be seen. Each marker is posed alone (IPPE); of the two planar
/// solutions of each, the pair whose normals agree best is kept (the markers share one flat sheet).
/// not_found when a marker is not seen; invalid_argument for a bad image or intrinsics.
[[nodiscard]] Result<CheckView> check_view(const cv::Mat& image, const io::CameraIntrinsics& camera,
                                           const CheckPattern& pattern);

/// Defaults sized in simulation (calibration_check_test): with the true intrinsics the 40 mm /
/// 120 mm pattern measures within 0.1 mm and 0.3 degrees; ignoring the distortion, an 8 % focal
/// length error or a 25 px principal point error each push a median past one of these.
struct CheckThresholds {
  double max_distance_error_mm = 0.5;
  double max_angle_error_deg = 0.5;
};

struct CheckSummary {
  double median_distance_error_mm = 0.0;  ///< of |error|
  double max_distance_error_mm = 0.0;
  double median_angle_error_deg = 0.0;
  double max_angle_error_deg = 0.0;
  bool pass = false;   ///< both medians within their thresholds
  std::string advice;  ///< what to do when it fails
};

/// invalid_argument for no views.
[[nodiscard]] Result<CheckSummary> summarize_check(const std::vector<CheckView>& views, const CheckThresholds& thresholds);

}  // namespace ignav::tracking
