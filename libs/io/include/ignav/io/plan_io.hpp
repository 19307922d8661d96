// SPDX-License-Identifier: BSD-3-Clause
// A plan on disk: one Slicer markups file (.mrk.json), with a "Fiducials" point list, a "Targets"
// point list and one Line markup per trajectory (first point the entry). Legacy .fcsv is read too.
#pragma once

#include <filesystem>
#include <vector>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/io/point_set_io.hpp"

namespace ignav::io {

[[nodiscard]] std::vector<Markup> plan_to_markups(const Plan& plan);
/// Point lists named like "target(s)" are targets, other point lists fiducials, Line markups
/// trajectories (first point the entry); undefined points and other markup types are skipped. A
/// line without exactly two defined points is an error naming it.
[[nodiscard]] Result<Plan> plan_from_markups(const std::vector<Markup>& markups);

/// Reads a plan file (.mrk.json or .fcsv); a missing file is an empty plan (a new one).
[[nodiscard]] Result<Plan> read_plan(const std::filesystem::path& path);
/// Writes the plan as .mrk.json (LPS) through a temporary file renamed into place, so a crash
/// leaves the old plan or the new one, never half of one.
[[nodiscard]] Result<void> write_plan(const std::filesystem::path& path, const Plan& plan);

}  // namespace ignav::io
