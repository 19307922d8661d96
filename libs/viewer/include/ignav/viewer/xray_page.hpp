// SPDX-License-Identifier: BSD-3-Clause
// The X-ray registration's side of the page's server (`ignav register xray --view`):
//   GET /api/session          {"mode": "xray", "ct", "plan" (empty), "xray" {"views" [{name, columns, rows}], "component"}} (TS Session)
//   GET /api/volume.nii       the CT, as the planner's page serves it
//   GET /api/isosurface       ?threshold=HU
//   GET /api/xray/state       XrayPageState (protocol.hpp); the first one starts the registration, so a page opened late sees it all
//   GET /api/xray/overlay     ?view=INDEX&at=start|best: a PNG, the radiograph with the model's edges at that pose
//   GET /api/xray/component   the component's mesh in the CT at the best poses (encode_mesh); 404 before it has a pose
// The queries are untrusted: a view that is not a whole number of the geometry's, or an `at` other
// than start and best, is a 400 that says what was expected.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "ignav/core/result.hpp"
#include "ignav/streaming/web_server.hpp"
#include "ignav/tasks/xray_workflow.hpp"

namespace ignav::viewer {

/// The routes above; the workflow must outlive them. The CT the page shows is the workflow's,
/// halved in-plane beyond max_view_voxels.
[[nodiscard]] Result<std::vector<streaming::web::Route>> xray_routes(tasks::XrayWorkflow& flow, const std::string& ct_name, std::size_t max_view_voxels);

/// `view=2&at=best` read: the view's index (below `views`) and whether the start is asked for.
[[nodiscard]] Result<std::pair<std::size_t, bool>> parse_overlay_query(const std::string& query, std::size_t views);

}  // namespace ignav::viewer
