// SPDX-License-Identifier: BSD-3-Clause
#include "plan.hpp"

#include <algorithm>
#include <cctype>
#include <set>

#include <fmt/format.h>

namespace ignav::cli {
namespace {

nlohmann::json xyz(const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); }

Result<Eigen::Vector3d> parse_xyz(const nlohmann::json& value, const std::string& what) {
  if (!value.is_array() || value.size() != 3) return fail(Errc::invalid_argument, fmt::format("{} must be [x, y, z], not {}", what, value.dump()));
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    const auto& v = value[static_cast<std::size_t>(i)];
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      return fail(Errc::invalid_argument, fmt::format("{} must hold three finite numbers, not {}", what, value.dump()));
    p(i) = v.get<double>();
  }
  return p;
}

Result<std::string> parse_label(const nlohmann::json& item, const std::string& list, std::size_t index, std::set<std::string>& seen) {
  if (!item.is_object() || !item.contains("label") || !item["label"].is_string())
    return fail(Errc::invalid_argument, fmt::format("{}[{}] needs a \"label\" string", list, index));
  std::string label = item["label"].get<std::string>();
  if (label.empty()) return fail(Errc::invalid_argument, fmt::format("{}[{}] has an empty label", list, index));
  if (!seen.insert(label).second) return fail(Errc::invalid_argument, fmt::format("{} holds the label '{}' twice", list, label));
  return label;
}

Result<std::vector<PlanPoint>> parse_points(const nlohmann::json& doc, const std::string& list) {
  std::vector<PlanPoint> out;
  if (!doc.contains(list)) return out;
  if (!doc[list].is_array()) return fail(Errc::invalid_argument, fmt::format("\"{}\" must be a list", list));
  std::set<std::string> seen;
  for (std::size_t i = 0; i < doc[list].size(); ++i) {
    const auto& item = doc[list][i];
    auto label = parse_label(item, list, i, seen);
    if (!label) return std::unexpected(label.error());
    auto p = parse_xyz(item.value("p_lps_mm", nlohmann::json()), fmt::format("{} '{}' p_lps_mm", list, *label));
    if (!p) return std::unexpected(p.error());
    out.push_back({*label, *p});
  }
  return out;
}

bool names_targets(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name.find("target") != std::string::npos;
}

}  // namespace

nlohmann::json plan_to_json(const Plan& plan) {
  nlohmann::json doc = {{"fiducials", nlohmann::json::array()}, {"targets", nlohmann::json::array()}, {"trajectories", nlohmann::json::array()}};
  for (const auto& f : plan.fiducials) doc["fiducials"].push_back({{"label", f.label}, {"p_lps_mm", xyz(f.p_lps_mm)}});
  for (const auto& t : plan.targets) doc["targets"].push_back({{"label", t.label}, {"p_lps_mm", xyz(t.p_lps_mm)}});
  for (const auto& t : plan.trajectories)
    doc["trajectories"].push_back({{"label", t.label}, {"entry_lps_mm", xyz(t.entry_lps_mm)}, {"target_lps_mm", xyz(t.target_lps_mm)}});
  return doc;
}

Result<Plan> plan_from_json(const nlohmann::json& doc) {
  if (!doc.is_object()) return fail(Errc::invalid_argument, "a plan must be a JSON object with fiducials, targets and trajectories");
  Plan plan;
  auto fiducials = parse_points(doc, "fiducials");
  if (!fiducials) return std::unexpected(fiducials.error());
  auto targets = parse_points(doc, "targets");
  if (!targets) return std::unexpected(targets.error());
  plan.fiducials = std::move(*fiducials);
  plan.targets = std::move(*targets);
  if (doc.contains("trajectories")) {
    if (!doc["trajectories"].is_array()) return fail(Errc::invalid_argument, "\"trajectories\" must be a list");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < doc["trajectories"].size(); ++i) {
      const auto& item = doc["trajectories"][i];
      auto label = parse_label(item, "trajectories", i, seen);
      if (!label) return std::unexpected(label.error());
      auto entry = parse_xyz(item.value("entry_lps_mm", nlohmann::json()), fmt::format("trajectory '{}' entry_lps_mm", *label));
      if (!entry) return std::unexpected(entry.error());
      auto target = parse_xyz(item.value("target_lps_mm", nlohmann::json()), fmt::format("trajectory '{}' target_lps_mm", *label));
      if (!target) return std::unexpected(target.error());
      if ((*entry - *target).norm() < 1e-3)
        return fail(Errc::invalid_argument, fmt::format("trajectory '{}' has its entry on its target: it needs a direction", *label));
      plan.trajectories.push_back({*label, *entry, *target});
    }
  }
  return plan;
}

std::vector<io::Markup> plan_to_markups(const Plan& plan) {
  std::vector<io::Markup> out;
  io::Markup fiducials{"Fiducial", "Fiducials", {}};
  for (const auto& f : plan.fiducials) fiducials.points.push_back({f.label, f.p_lps_mm, true, "registration fiducial"});
  out.push_back(std::move(fiducials));
  io::Markup targets{"Fiducial", "Targets", {}};
  for (const auto& t : plan.targets) targets.points.push_back({t.label, t.p_lps_mm, true, "target"});
  out.push_back(std::move(targets));
  for (const auto& t : plan.trajectories)
    out.push_back({"Line", t.label, {{"entry", t.entry_lps_mm, true, "entry"}, {"target", t.target_lps_mm, true, "target"}}});
  return out;
}

Result<Plan> plan_from_markups(const std::vector<io::Markup>& markups) {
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
  auto markups = io::read_markups(path);
  if (!markups) return fail(markups.error(), fmt::format("reading the plan {}", path.string()));
  return plan_from_markups(*markups);
}

Result<void> write_plan(const std::filesystem::path& path, const Plan& plan) {
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const auto temporary = dir / fmt::format(".{}.saving.mrk.json", path.filename().string());
  if (auto ok = io::write_markups(temporary, plan_to_markups(plan)); !ok) return ok;
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    return fail(Errc::io, fmt::format("cannot save the plan as {}: {}", path.string(), ec.message()));
  }
  return {};
}

}  // namespace ignav::cli
