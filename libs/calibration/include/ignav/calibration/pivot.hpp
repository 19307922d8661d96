// SPDX-License-Identifier: BSD-3-Clause
// Pivot calibration of a pointer's tip, and axis (spin) calibration of a needle or drill guide,
// from tracked poses T_tracker_tool.
//
// Pivoting the tip in a divot keeps one point still in both frames: R_i p_tip + t_i = p_pivot for
// every pose. Three estimators are offered:
//  - least_squares: the stacked linear system [R_i | -I] [p_tip; p_pivot] = -t_i (Yaniv, "Which
//    pivot calibration?", SPIE 2015), solved by SVD; its condition number is reported.
//  - sphere: the tool origin moves on a sphere about the pivot; an algebraic sphere fit gives the
//    pivot, the tip follows as the mean of R_i^T (p_pivot - t_i).
//  - ransac: least squares on random minimal sets of three poses, the largest consensus refitted;
//    for recordings where the tip slipped out of the divot now and then.
// Each reports the residual |R_i p_tip + t_i - p_pivot| per pose and its RMS, and the rotation
// span actually covered: the extent of the rotations about their second most rotated axis, since
// turning about one axis alone (spinning the pointer about its shaft, or tilting it in one plane)
// leaves part of the tip undetermined. Acceptance is the caller's.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::calibration {

enum class PivotMethod { least_squares, sphere, ransac };

struct PivotOptions {
  PivotMethod method = PivotMethod::least_squares;
  double min_rotation_span_deg = 20.0;  ///< less than this cannot locate the tip along the shaft
  std::size_t min_poses = 10;
  // ransac
  double inlier_threshold_mm = 1.0;
  int ransac_iterations = 300;
  std::uint32_t seed = 1;
};

struct PivotCalibration {
  Eigen::Vector3d p_tool_tip = Eigen::Vector3d::Zero();        ///< the tip in the tool frame, mm
  Eigen::Vector3d p_tracker_pivot = Eigen::Vector3d::Zero();   ///< the divot in the tracker frame, mm
  double rms_mm = 0.0;                                         ///< over the poses used
  std::vector<double> residuals_mm;                            ///< per input pose (outliers included)
  std::vector<bool> used;                                      ///< per input pose: in the final fit
  std::size_t poses_used = 0;
  double rotation_span_deg = 0.0;  ///< about the second most rotated axis, over the poses used
  double condition = 0.0;          ///< of the final linear system
};

/// invalid_argument for fewer than min_poses poses, a non-rigid or non-finite pose, or bad options;
/// ill_conditioned when the rotation span is below min_rotation_span_deg (the message says how many
/// degrees were seen and how many are needed), or when RANSAC finds no consensus of min_poses.
[[nodiscard]] Result<PivotCalibration> calibrate_pivot(std::span<const Rigid3> T_tracker_tool, const PivotOptions& options = {});

/// The largest rotation angle between two of the poses (deg); poses beyond 400 are subsampled evenly.
[[nodiscard]] double rotation_span_deg(std::span<const Rigid3> T_tracker_tool);

struct AxisOptions {
  double min_rotation_span_deg = 30.0;
  std::size_t min_poses = 10;
};

/// The tool spun about a fixed line (its shaft in a guide): the line in the tool frame.
struct AxisCalibration {
  Eigen::Vector3d direction_tool = Eigen::Vector3d::UnitZ();  ///< unit, sign: towards +z of the tool where defined
  Eigen::Vector3d point_tool = Eigen::Vector3d::Zero();       ///< the line's point nearest the tool origin
  double rms_mm = 0.0;        ///< scatter of the line's points in the tracker frame across poses
  double rms_axis_deg = 0.0;  ///< scatter of the per-pose rotation axes about the estimate
  double rotation_span_deg = 0.0;
  std::size_t poses_used = 0;
};

/// invalid_argument for too few or bad poses; ill_conditioned for too little spin.
[[nodiscard]] Result<AxisCalibration> calibrate_axis(std::span<const Rigid3> T_tracker_tool, const AxisOptions& options = {});

}  // namespace ignav::calibration
