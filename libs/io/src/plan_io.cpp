// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/plan_io.hpp"

#include <algorithm>
#include <cctype>
#include <string>

#include <fmt/format.h>

namespace ignav::io {
namespace {

bool names_targets(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name.find("target") != std::string::npos;
}

}  // namespace

std::vector<Markup> plan_to_markups(const Plan& plan) {
  std::vector<Markup> out;
  Markup fiducials{"Fiducial", "Fiducials", {}};
  for (const auto& f : plan.fiducials) fiducials.points.push_back({f.label, f.p_lps_mm, true, "registration fiducial"});
  out.push_back(std::move(fiducials));
  Markup targets{"Fiducial", "Targets", {}};
  for (const auto& t : plan.targets) targets.points.push_back({t.label, t.p_lps_mm, true, "target"});
  out.push_back(std::move(targets));
  for (const auto& t : plan.trajectories)
    out.push_back({"Line", t.label, {{"entry", t.entry_lps_mm, true, "entry"}, {"target", t.target_lps_mm, true, "target"}}});
  return out;
}

Result<Plan> plan_from_markups(const std::vector<Markup>& markups) {
  Plan plan;
  for (const auto& m : markups) {
    if (m.type == "Fiducial") {
      auto& list = names_targets(m.name) ? plan.targets : plan.fiducials;
      for (const auto& p : m.points)
        if (p.defined) list.push_back({p.label.empty() ? fmt::format("{}-{}", m.name, list.size() + 1) : p.label, p.p_lps_mm});
    } else if (m.type == "Line") {
      std::vector<Eigen::Vector3d> points;
      for (const auto& p : m.points)
        if (p.defined) points.push_back(p.p_lps_mm);
      if (points.size() != 2)
        return fail(Errc::invalid_argument, fmt::format("the line '{}' has {} defined points; a trajectory needs its entry and target", m.name, points.size()));
      plan.trajectories.push_back({m.name.empty() ? fmt::format("Trajectory-{}", plan.trajectories.size() + 1) : m.name, points[0], points[1]});
    }
  }
  return plan;
}

Result<Plan> read_plan(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Plan{};
  auto markups = read_markups(path);
  if (!markups) return fail(markups.error(), fmt::format("reading the plan {}", path.string()));
  return plan_from_markups(*markups);
}

Result<void> write_plan(const std::filesystem::path& path, const Plan& plan) {
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const auto temporary = dir / fmt::format(".{}.saving.mrk.json", path.filename().string());
  if (auto ok = write_markups(temporary, plan_to_markups(plan)); !ok) return ok;
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    return fail(Errc::io, fmt::format("cannot save the plan as {}: {}", path.string(), ec.message()));
  }
  return {};
}

}  // namespace ignav::io
