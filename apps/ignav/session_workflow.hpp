// SPDX-License-Identifier: BSD-3-Clause
// The navigation page's guided workflows on the wire: the workflow's status as the JSON the page
// reads, and the page's commands ({"command": "workflow", "action": "pivot.start", ...}) applied.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/navigation/workflow.hpp"
#include "plan.hpp"

namespace ignav::cli {

[[nodiscard]] nlohmann::json workflow_json(const navigation::WorkflowStatus& status);

/// action: pivot.start, pivot.finish, registration.start [label: redo that fiducial],
/// registration.skip, registration.accept, surface.start, surface.finish, accuracy.start (label),
/// cancel (streaming::web::kWorkflowActions, which the page's commands are checked against).
/// invalid_argument names an unknown action (a keyboard's hotspot may name one); the workflow's own
/// refusals pass through.
[[nodiscard]] Result<void> apply_workflow_command(navigation::Workflow& workflow, std::string_view action, const std::string& label = {});

/// The plan's points as the workflow takes them: fiducials, and targets with each trajectory's target.
[[nodiscard]] std::vector<navigation::PlannedPoint> planned_fiducials(const Plan& plan);
[[nodiscard]] std::vector<navigation::PlannedPoint> planned_targets(const Plan& plan);

}  // namespace ignav::cli
