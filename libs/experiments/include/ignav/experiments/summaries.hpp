// SPDX-License-Identifier: BSD-3-Clause
// The evaluations' reports as a person reads them (the command line prints these; --json prints
// the reports themselves): tables and one-line summaries with the study's figures beside ours.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace ignav::experiments {

/// run_tracking_accuracy's report: the 27 locations' table, both methods' statistics, the target.
[[nodiscard]] std::string tracking_accuracy_summary(const nlohmann::json& report);
/// run_registration_mc's report: FRE, the FLE estimate and TRE per N.
[[nodiscard]] std::string registration_mc_summary(const nlohmann::json& report);
/// run_needle_robot_eval's report: per scan, then the summary beside the study's.
[[nodiscard]] std::string needle_robot_summary(const nlohmann::json& report);

/// run_tre_map's report: the RMS and the largest TRE and the file written.
[[nodiscard]] std::string tre_map_summary(const nlohmann::json& report);
/// run_tracking_rate's report: the rate, the latency, the share of frames with every tool.
[[nodiscard]] std::string tracking_rate_summary(const nlohmann::json& report);

/// run_xray_capture_range's report: the success rate and the mTRE per offset.
[[nodiscard]] std::string xray_capture_summary(const nlohmann::json& report);

/// run_xray_robot_eval's report: the hand-eye solvers, the trajectories, both methods beside the study's.
[[nodiscard]] std::string xray_robot_summary(const nlohmann::json& report);

}  // namespace ignav::experiments
