// SPDX-License-Identifier: BSD-3-Clause
// `ignav calibrate`: calibrations from files, each a report (JSON).
//   camera        Zhang's calibration from images of a checkerboard or a ChArUco board
//   camera-check  the calibration check pattern's printed distance and angle, measured
//   pivot, axis   a pointer's tip (pivot) or a tool's axis from a recording of its poses
//   hand-eye      AX = XB from robot and camera poses, every solver, with leave-one-out
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/core/result.hpp"
#include "ignav/tasks/options.hpp"
#include "ignav/tracking/calibration_check.hpp"

namespace ignav::tasks {


/// images: a glob (quote it); board: --board's spelling; square_mm: the square's edge.
struct CameraCalibrationOptions {
  std::string images;
  std::string board;
  double square_mm = 0.0;
  std::filesystem::path out;
  std::function<void(double)> progress;  ///< the fraction of images searched
};

struct CameraCheckOptions {
  std::filesystem::path intrinsics;
  std::string images;
  tracking::CheckPattern pattern;
  tracking::CheckThresholds thresholds;
};

struct PoseCalibrationOptions {
  std::filesystem::path poses;
  std::string transform;
  std::string method = "lsq";
  double min_span_deg = 0;  // 0: the estimator's default
  std::filesystem::path out;
};

struct HandEyeOptions {
  std::filesystem::path robot;
  std::string robot_transform;
  std::filesystem::path camera;
  std::string camera_transform;
  std::string method = "all";
  bool leave_one_out = false;
  std::filesystem::path out;
};

/// Every image searched; those without a board (or of another size) are listed with the reason.
/// Writes the intrinsics (OpenCV YAML) to out when given.
[[nodiscard]] Result<nlohmann::json> calibrate_camera_images(const CameraCalibrationOptions& options);

/// One image's board as a calibration view: the board's points (mm) and where they were found
/// (a ChArUco board's corners seen, at least 6; every corner or circle of the others). The
/// detector's error (not_found saying what was seen) where the board is not there.
[[nodiscard]] Result<calibration::CalibrationView> detect_board_view(const cv::Mat& image, const BoardSpec& board, double square_mm, const std::string& name);
[[nodiscard]] Result<nlohmann::json> check_camera(const CameraCheckOptions& options);
[[nodiscard]] Result<nlohmann::json> calibrate_pivot_recording(const PoseCalibrationOptions& options);
[[nodiscard]] Result<nlohmann::json> calibrate_axis_recording(const PoseCalibrationOptions& options);
[[nodiscard]] Result<nlohmann::json> calibrate_hand_eye_files(const HandEyeOptions& options);

}  // namespace ignav::tasks
