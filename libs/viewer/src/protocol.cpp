// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/viewer/protocol.hpp"

#include <cmath>
#include <cstring>
#include <numbers>
#include <set>

#include <fmt/format.h>

#include "ignav/io/json_values.hpp"

namespace ignav::viewer {

using nlohmann::json;
namespace nav = navigation;
using io::json_xyz;

namespace {

std::string state(nav::StepState s) { return std::string(nav::to_string(s)); }

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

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

json keyboard_json(const nav::KeyboardStatus& k) {
  json out{{"touching", k.touching ? json(*k.touching) : json(nullptr)}, {"progress", k.progress}};
  if (k.last) out["last"] = {{"name", k.last->name}, {"action", k.last->action}, {"seq", k.last->seq}, {"result", k.last->result}};
  return out;
}

}  // namespace

json state_message(const nav::ViewState& v, std::string_view tracker, std::string_view tracker_error) {
  json s{{"type", "state"},
         {"seq", v.seq},
         {"visibility", std::string(nav::to_string(v.visibility))},
         {"age_ms", std::chrono::duration<double, std::milli>(v.age).count()},
         {"tracker", std::string(tracker)}};
  if (!tracker_error.empty()) s["tracker_error"] = std::string(tracker_error);
  if (v.frame_wall_ms) {
    s["frame_wall_ms"] = *v.frame_wall_ms;
    json tools = json::array();
    for (const auto& t : v.tools) {
      json tool{{"name", t.name}, {"status", std::string(to_string(t.status))}};
      if (t.p_mm) tool["p_mm"] = json_xyz(*t.p_mm);
      tools.push_back(std::move(tool));
    }
    s["tools"] = std::move(tools);
    s["tools_frame"] = v.tools_frame;
  }
  if (v.visibility == nav::Visibility::ok) {  // only then is there anything to show as current
    s["tip_lps_mm"] = json_xyz(v.tip_lps_mm);
    s["pointing_lps"] = json_xyz(v.pointing_lps);
    json targets = json::array();
    for (const auto& t : v.targets)
      targets.push_back({{"label", t.label}, {"distance_mm", t.guidance.distance_mm}, {"tip_to_target_lps", json_xyz(t.guidance.tip_to_target)}});
    s["targets"] = std::move(targets);
    json paths = json::array();
    for (const auto& t : v.trajectories) {
      const auto& g = t.guidance;
      paths.push_back({{"label", t.label}, {"distance_mm", g.distance_to_target_mm}, {"depth_mm", g.depth_to_target_mm}, {"lateral_mm", g.lateral_mm},
                       {"angle_deg", g.angle_rad * 180 / std::numbers::pi}, {"tip_to_line_lps", json_xyz(g.tip_to_line)}});
    }
    s["trajectories"] = std::move(paths);
  }
  s["workflow"] = workflow_json(v.workflow);
  if (v.keyboard) s["keyboard"] = keyboard_json(*v.keyboard);
  if (v.script) s["session"] = script_json(*v.script);
  return s;
}

json workflow_json(const nav::WorkflowStatus& s) {
  json pivot{{"state", state(s.pivot.state)},
             {"poses", s.pivot.poses},
             {"rotation_span_deg", s.pivot.rotation_span_deg},
             {"seconds", s.pivot.seconds},
             {"message", s.pivot.message}};
  if (s.pivot.result) {
    pivot["p_tool_tip_mm"] = json_xyz(s.pivot.result->p_tool_tip);
    pivot["rms_mm"] = s.pivot.result->rms_mm;
    pivot["poses_used"] = s.pivot.result->poses_used;
  }
  json fiducials = json::array();
  for (const auto& f : s.registration.fiducials)
    fiducials.push_back({{"label", f.label}, {"touched", f.p_reference.has_value()}, {"residual_mm", f.residual_mm}, {"spread_mm", f.rms_spread_mm}});
  json targets = json::array();
  for (const auto& t : s.registration.targets) targets.push_back({{"label", t.label}, {"predicted_tre_mm", t.predicted_tre_mm}});
  json registration{{"state", state(s.registration.state)},
                    {"current", s.registration.current},
                    {"hold_progress", s.registration.hold_progress},
                    {"fiducials", fiducials},
                    {"fre_mm", optional_number(s.registration.fre_mm)},
                    {"fle_estimate_mm", s.registration.fle_estimate_mm},
                    {"targets", targets},
                    {"warnings", s.registration.warnings},
                    {"rejected_touches", s.registration.rejected_touches},
                    {"message", s.registration.message}};
  json surface{{"state", state(s.surface.state)},
               {"model_available", s.surface.model_available},
               {"samples", s.surface.samples},
               {"points", s.surface.points},
               {"coverage", optional_number(s.surface.coverage)},
               {"min_coverage", s.surface.min_coverage},
               {"search_progress", s.surface.search_progress},
               {"message", s.surface.message}};
  if (s.surface.result)
    surface["result"] = {{"rms_mm", s.surface.result->rms_mm},
                         {"inlier_fraction", s.surface.result->inlier_fraction},
                         {"optimal", s.surface.result->optimal},
                         {"seconds", s.surface.result->seconds}};
  json checks = json::array();
  for (const auto& c : s.accuracy.checks) checks.push_back({{"label", c.label}, {"error_mm", c.error_mm}, {"error_lps", json_xyz(c.error_lps)}});
  json accuracy{{"state", state(s.accuracy.state)},
                {"label", s.accuracy.label},
                {"hold_progress", s.accuracy.hold_progress},
                {"checks", checks},
                {"message", s.accuracy.message}};
  return {{"active", std::string(nav::to_string(s.active))},
          {"tip_known", s.tip_known},
          {"registered", s.registered},
          {"registered_by", s.registered_by},
          {"pivot", pivot},
          {"registration", registration},
          {"surface", surface},
          {"accuracy", accuracy}};
}

json script_json(const nav::ScriptStatus& s) {
  json out{{"phase", s.phase}, {"pivot_s", s.pivot_s}, {"registration_end_s", s.registration_end_s}};
  if (!s.failure.empty()) out["failure"] = s.failure;
  if (s.camera) {
    const auto& c = *s.camera;
    out["camera"] = {{"views", c.views}, {"views_rendered", c.views_rendered}, {"board", c.board}, {"rms_px", c.rms_px}, {"fx_px", c.fx_px},
                     {"fx_error_percent", c.fx_error_percent}, {"cx_error_px", c.cx_error_px}, {"cy_error_px", c.cy_error_px}, {"seconds", c.seconds}};
  }
  json truth = json::object();
  if (s.true_tip_error_mm) truth["tip_error_mm"] = *s.true_tip_error_mm;
  if (s.true_target_errors) {
    json targets = json::array();
    for (const auto& t : *s.true_target_errors) targets.push_back({{"label", t.label}, {"true_tre_mm", t.true_tre_mm}});
    truth["targets"] = std::move(targets);
  }
  out["truth"] = std::move(truth);
  return out;
}

std::string error_message(std::string_view action, std::string_view text) {
  const json reply{{"type", "error"}, {"action", std::string(action)}, {"text", std::string(text)}};
  return reply.dump(-1, ' ', false, json::error_handler_t::replace);
}

nlohmann::json plan_to_json(const Plan& plan) {
  nlohmann::json doc = {{"fiducials", nlohmann::json::array()}, {"targets", nlohmann::json::array()}, {"trajectories", nlohmann::json::array()}};
  for (const auto& f : plan.fiducials) doc["fiducials"].push_back({{"label", f.label}, {"p_lps_mm", json_xyz(f.p_lps_mm)}});
  for (const auto& t : plan.targets) doc["targets"].push_back({{"label", t.label}, {"p_lps_mm", json_xyz(t.p_lps_mm)}});
  for (const auto& t : plan.trajectories)
    doc["trajectories"].push_back({{"label", t.label}, {"entry_lps_mm", json_xyz(t.entry_lps_mm)}, {"target_lps_mm", json_xyz(t.target_lps_mm)}});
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

std::string encode_mesh(const Mesh& m) {
  std::string body;
  body.resize(8 + 12 * m.points.size() + 12 * m.triangles.size());
  char* out = body.data();
  const auto put = [&out](const auto value) {
    std::memcpy(out, &value, sizeof value);  // x86 and ARM are little-endian, as the page reads it
    out += sizeof value;
  };
  put(static_cast<std::uint32_t>(m.points.size()));
  put(static_cast<std::uint32_t>(m.triangles.size()));
  for (const auto& p : m.points)
    for (int a = 0; a < 3; ++a) put(static_cast<float>(p[a]));
  for (const auto& t : m.triangles)
    for (const auto i : t) put(static_cast<std::uint32_t>(i));
  return body;
}

namespace {

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

nlohmann::json robot_detection_json(const tasks::HolderRegistration& r, std::size_t model_points, double holder_radius_mm, double holder_length_mm) {
  nlohmann::json beads = nlohmann::json::array(), corners = nlohmann::json::array();
  for (const auto& b : r.found.detection.beads) beads.push_back(io::json_xyz(b.p_lps_mm));
  for (const auto& c : r.workspace_lps_mm) corners.push_back(io::json_xyz(c));
  const auto& m = r.found.match;
  return {{"beads_lps_mm", beads},
          {"matched", m.matched},
          {"model_points", model_points},
          {"correspondence", m.correspondence},
          {"rms_mm", m.rms_mm},
          {"second_best", {{"rms_mm", m.second_best.rms_mm}, {"matched", m.second_best.matched}}},
          {"ambiguous", m.ambiguous},
          {"warnings", r.found.warnings},
          {"outside_volume", r.found.outside_volume},
          {"T_image_holder", io::to_json_row_major(r.T_image_holder.matrix())},
          {"T_image_robot", io::to_json_row_major(r.T_image_robot.matrix())},
          {"scan_joints_mm", r.scan_joints},
          {"workspace_lps_mm", corners},
          {"holder", {{"radius_mm", holder_radius_mm}, {"length_mm", holder_length_mm}}}};
}

nlohmann::json path_check_json(const tasks::PathCheck& c) {
  return {{"label", c.path.label},
          {"entry_lps_mm", io::json_xyz(c.path.entry_lps_mm)},
          {"target_lps_mm", io::json_xyz(c.path.target_lps_mm)},
          {"entry_robot_mm", io::json_xyz(c.entry_robot)},
          {"target_robot_mm", io::json_xyz(c.target_robot)},
          {"reachable", c.alignment.reachable},
          {"reason", c.alignment.reason},
          {"joints_mm", c.alignment.joints},
          {"residual_angle_deg", c.alignment.residual_angle_rad * 180 / std::numbers::pi},
          {"residual_offset_mm", c.alignment.residual_offset_mm},
          {"predicted_tre_mm", finite_or_null(c.predicted_tre_mm)}};
}

nlohmann::json robot_state_json(const tasks::RobotWorkflowState& s) {
  return {{"address", s.address},
          {"connected", s.connected},
          {"robot_state", s.robot_state ? nlohmann::json(std::string(robot::to_string(*s.robot_state))) : nlohmann::json(nullptr)},
          {"joints_mm", s.joints},
          {"T_image_holder_live", s.T_image_holder_live ? io::to_json_row_major(s.T_image_holder_live->matrix()) : nlohmann::json(nullptr)},
          {"phase", std::string(tasks::to_string(s.phase))},
          {"message", s.message},
          {"aligning", s.aligning ? path_check_json(*s.aligning) : nlohmann::json(nullptr)},
          {"commanded_joints_mm", s.commanded ? nlohmann::json(*s.commanded) : nlohmann::json(nullptr)},
          {"achieved", s.achieved ? tasks::to_json(*s.achieved) : nlohmann::json(nullptr)},
          {"move_seconds", s.move_seconds}};
}

nlohmann::json xray_state_json(const tasks::XrayWorkflowState& s) {
  const auto search_json = [](const xray::SearchProgress& p) {
    return nlohmann::json{{"factor", p.factor}, {"level", p.level},           {"levels", p.levels},        {"run", p.run},
                          {"runs", p.runs},     {"evaluations", p.evaluations}, {"similarity", p.similarity}};
  };
  nlohmann::json history = nlohmann::json::array();
  for (const auto& [phase, p] : s.history) {
    auto row = search_json(p);
    row["stage"] = std::string(tasks::to_string(phase));
    history.push_back(std::move(row));
  }
  const nlohmann::json search = s.search ? search_json(*s.search) : nlohmann::json(nullptr);
  const auto matrix = [](const std::optional<Rigid3>& T) { return T ? io::to_json_row_major(T->matrix()) : nlohmann::json(nullptr); };
  return {{"phase", std::string(tasks::to_string(s.phase))},
          {"search", search},
          {"history", history},
          {"revision", s.revision},
          {"T_carm_ct", io::to_json_row_major(s.T_carm_ct.matrix())},
          {"T_carm_component", matrix(s.T_carm_component)},
          {"T_ct_component", matrix(s.T_carm_component ? std::optional<Rigid3>(s.T_carm_ct.inverse() * *s.T_carm_component) : std::nullopt)},
          {"seconds", s.seconds},
          {"message", s.message},
          {"result", s.result.is_null() ? nlohmann::json(nullptr) : s.result}};
}

nlohmann::json rescan_json(const tasks::Rescan& r) {
  nlohmann::json beads = nlohmann::json::array();
  for (const auto& b : r.found.detection.beads) beads.push_back(io::json_xyz(b.p_lps_mm));
  return {{"joints_mm", r.joints},
          {"beads_lps_mm", beads},
          {"matched", r.found.match.matched},
          {"rms_mm", r.found.match.rms_mm},
          {"T_image_holder", io::to_json_row_major(r.found.match.T_candidates_model.matrix())},
          {"achieved", tasks::to_json(r.axis)}};
}

}  // namespace ignav::viewer
