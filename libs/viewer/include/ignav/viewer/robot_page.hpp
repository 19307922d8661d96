// SPDX-License-Identifier: BSD-3-Clause
// The needle robot's side of the page's server, beside the planner's (planning_page.hpp):
//   POST /api/robot/detect  {}                                        -> RobotDetection
//   POST /api/robot/check   {"label", "entry_lps_mm", "target_lps_mm"} -> PathCheck
//   POST /api/robot/align   the same                                  -> PathCheck; the move runs, /api/robot/state follows it
//   POST /api/robot/rescan  {}                                        -> RobotRescan (the simulated scanner only)
//   GET  /api/robot/state                                             -> RobotPageState
// The bodies are untrusted: a path must have a label and two points of three finite numbers.
// Errors are {"error": message} with 400 (bad input), 404 (no scanner), 409 (the robot's state),
// 422 (the CT or the model cannot give an answer), 504 (the robot did not answer), 500 otherwise.
// detect and rescan run on the server's thread (a rescan renders a CT: seconds).
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/streaming/web_server.hpp"
#include "ignav/tasks/robot_workflow.hpp"

namespace ignav::viewer {

/// {"label", "entry_lps_mm", "target_lps_mm"} checked; errors name the key and the value.
[[nodiscard]] Result<Trajectory> trajectory_from_json(const nlohmann::json& doc);

/// The routes above; the workflow must outlive them.
[[nodiscard]] std::vector<streaming::web::Route> robot_routes(tasks::RobotWorkflow& flow, double holder_radius_mm, double holder_length_mm);

}  // namespace ignav::viewer
