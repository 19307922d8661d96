// SPDX-License-Identifier: BSD-3-Clause
// A surgical plan: named registration fiducials, targets, and entry -> target trajectories, in
// patient LPS millimetres. On disk it is one Slicer markups file (.mrk.json): a "Fiducials" point
// list, a "Targets" point list, and one Line markup per trajectory; in the viewer it is JSON.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/io/point_set_io.hpp"

namespace ignav::cli {

struct PlanPoint {
  std::string label;
  Eigen::Vector3d p_lps_mm = Eigen::Vector3d::Zero();
};

struct Trajectory {
  std::string label;
  Eigen::Vector3d entry_lps_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_lps_mm = Eigen::Vector3d::Zero();
};

struct Plan {
  std::vector<PlanPoint> fiducials;
  std::vector<PlanPoint> targets;
  std::vector<Trajectory> trajectories;
};

/// {"fiducials": [{"label", "p_lps_mm": [x, y, z]}], "targets": [...],
///  "trajectories": [{"label", "entry_lps_mm", "target_lps_mm"}]}
[[nodiscard]] nlohmann::json plan_to_json(const Plan& plan);
/// The viewer's JSON, checked: labels non-empty and unique within their list, coordinates three
/// finite numbers, a trajectory's entry and target apart. Errors name the item and the value.
[[nodiscard]] Result<Plan> plan_from_json(const nlohmann::json& doc);

[[nodiscard]] std::vector<io::Markup> plan_to_markups(const Plan& plan);
/// Point lists named like "target(s)" are targets, other point lists fiducials, Line markups
/// trajectories (first point the entry); undefined points and other markup types are skipped.
[[nodiscard]] Result<Plan> plan_from_markups(const std::vector<io::Markup>& markups);

/// Reads a plan file (.mrk.json or .fcsv); a missing file is an empty plan.
[[nodiscard]] Result<Plan> read_plan(const std::filesystem::path& path);
/// Writes the plan as .mrk.json (LPS) through a temporary file renamed into place, so a crash
/// leaves the old plan or the new one, never half of one.
[[nodiscard]] Result<void> write_plan(const std::filesystem::path& path, const Plan& plan);

}  // namespace ignav::cli
