// SPDX-License-Identifier: BSD-3-Clause
// The tasks' reports as a person reads them (the command line prints these; --json prints the
// reports themselves).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace ignav::tasks {

/// calibrate_camera_images's report: the intrinsics, the RMS, each view's; out: the file written (empty: none).
[[nodiscard]] std::string calibrate_camera_summary(const nlohmann::json& report, const std::filesystem::path& out);
/// calibrate_pivot_recording's report: the tip, the pivot, the RMS and the rotation span.
[[nodiscard]] std::string calibrate_pivot_summary(const nlohmann::json& report, const std::filesystem::path& out);
/// calibrate_axis_recording's report: the axis, its RMS and the spin.
[[nodiscard]] std::string calibrate_axis_summary(const nlohmann::json& report);
/// calibrate_hand_eye_files's report: every solver's X and residuals, AX = ZB.
[[nodiscard]] std::string calibrate_hand_eye_summary(const nlohmann::json& report, const std::filesystem::path& out);
/// check_camera's report: per view, the medians against their limits, PASS or FAIL.
[[nodiscard]] std::string camera_check_summary(const nlohmann::json& report);

/// calibrate_laser_plane_images's report: the camera, the plane with its RMS and uncertainty, each pair's.
[[nodiscard]] std::string laser_plane_summary(const nlohmann::json& report);

/// register_xray's report: the time, the similarity, the files written.
[[nodiscard]] std::string register_xray_summary(const nlohmann::json& report);
/// render_drrs's report: per view its size, time and largest line integral.
[[nodiscard]] std::string render_drrs_summary(const nlohmann::json& report);
/// simulate_spine_xray's report: what was written and where the guide stands.
[[nodiscard]] std::string spine_xray_summary(const nlohmann::json& report);

}  // namespace ignav::tasks
