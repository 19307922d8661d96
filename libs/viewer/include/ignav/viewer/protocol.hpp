// SPDX-License-Identifier: BSD-3-Clause
// The page's protocol, server side: every JSON message and binary body the server sends the
// browser page, encoded in this one place. The page's TypeScript types (web/src/protocol.ts) are
// checked against what these functions write by the `web_protocol` test, so the two cannot drift.
// The page's commands to the server are parsed in streaming/viewer_command.hpp.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "ignav/core/mesh.hpp"
#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/navigation/session.hpp"
#include "ignav/navigation/workflow.hpp"
#include "ignav/tasks/robot_workflow.hpp"
#include "ignav/tasks/xray_workflow.hpp"

namespace ignav::viewer {

/// The navigation state, streamed over the WebSocket many times a second (TS NavState):
/// {"type": "state", "seq", "visibility", "age_ms", "tracker", "tracker_error"?, "frame_wall_ms"?,
///  "tools"?, "tools_frame"?, and when the pointer can be shown: "tip_lps_mm", "pointing_lps",
///  "targets", "trajectories"; "workflow", "keyboard"?, "session"?}. tracker: the tracker's state
/// (connected, tracking, ...); tracker_error: empty for none.
[[nodiscard]] nlohmann::json state_message(const navigation::ViewState& state, std::string_view tracker, std::string_view tracker_error);

/// The guided workflows' status (TS WorkflowStatus).
[[nodiscard]] nlohmann::json workflow_json(const navigation::WorkflowStatus& status);
/// A scripted session's status (TS DemoStatus).
[[nodiscard]] nlohmann::json script_json(const navigation::ScriptStatus& status);
/// A refused command, sent to the page that sent it: {"type": "error", "action", "text"}.
[[nodiscard]] std::string error_message(std::string_view action, std::string_view text);

/// {"fiducials": [{"label", "p_lps_mm": [x, y, z]}], "targets": [...],
///  "trajectories": [{"label", "entry_lps_mm", "target_lps_mm"}]} (TS Plan).
[[nodiscard]] nlohmann::json plan_to_json(const Plan& plan);
/// The page's plan, checked: labels non-empty and unique within their list, coordinates three
/// finite numbers, a trajectory's entry and target apart. Errors name the item and the value.
[[nodiscard]] Result<Plan> plan_from_json(const nlohmann::json& doc);

/// The needle robot's page (TS RobotDetection): the holder found and the robot registered:
/// {"beads_lps_mm", "matched", "model_points", "correspondence", "rms_mm", "second_best" {rms_mm,
///  matched}, "ambiguous", "warnings", "outside_volume", "T_image_holder", "T_image_robot"
///  (row-major 4x4), "scan_joints_mm", "workspace_lps_mm" (8 corners), "holder" {radius_mm,
///  length_mm}}.
[[nodiscard]] nlohmann::json robot_detection_json(const tasks::HolderRegistration& r, std::size_t model_points, double holder_radius_mm,
                                                  double holder_length_mm);
/// A path checked against the robot's reach (TS PathCheck): {"label", "entry_lps_mm",
/// "target_lps_mm", "entry_robot_mm", "target_robot_mm", "reachable", "reason", "joints_mm",
/// "residual_angle_deg", "residual_offset_mm", "predicted_tre_mm"}.
[[nodiscard]] nlohmann::json path_check_json(const tasks::PathCheck& c);
/// The workflow's state, polled by the page (TS RobotPageState): {"address", "connected",
/// "robot_state" (or null), "joints_mm", "T_image_holder_live" (or null), "phase", "message",
/// "aligning" (PathCheck or null), "commanded_joints_mm" (or null), "achieved" {angle_deg,
/// target_offset_mm, entry_offset_mm} (or null), "move_seconds"}.
[[nodiscard]] nlohmann::json robot_state_json(const tasks::RobotWorkflowState& s);
/// A rescan at the pose reached (TS RobotRescan): {"joints_mm", "beads_lps_mm", "matched", "rms_mm",
/// "T_image_holder", "achieved" {angle_deg, target_offset_mm, entry_offset_mm}}.
[[nodiscard]] nlohmann::json rescan_json(const tasks::Rescan& r);

/// The X-ray registration, polled by the page (TS XrayPageState): {"phase" (loaded, patient,
/// component, done, failed), "search" {factor, level, levels, run, runs, evaluations, similarity}
/// (or null), "history" [the same with "stage" (patient or component), every report so far], "revision", "T_carm_ct", "T_carm_component" (or null), "T_ct_component" (or null),
/// "seconds", "message", "result" (register_xray's report, or null)}.
[[nodiscard]] nlohmann::json xray_state_json(const tasks::XrayWorkflowState& s);

/// A triangle mesh as the page reads it (surface.ts): little-endian uint32 point count, uint32
/// triangle count, float32 x y z per point (LPS mm), uint32 i j k per triangle.
[[nodiscard]] std::string encode_mesh(const Mesh& mesh);

}  // namespace ignav::viewer
