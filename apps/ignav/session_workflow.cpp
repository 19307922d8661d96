// SPDX-License-Identifier: BSD-3-Clause
#include "session_workflow.hpp"

#include <fmt/format.h>

#include "cli.hpp"

namespace ignav::cli {

using nlohmann::json;
namespace nav = navigation;

namespace {

std::string state(nav::StepState s) { return std::string(nav::to_string(s)); }

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

}  // namespace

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

Result<void> apply_workflow_command(nav::Workflow& w, std::string_view action, const std::string& label) {
  if (action == "pivot.start") return w.start_pivot();
  if (action == "pivot.finish") return w.finish_pivot();
  if (action == "registration.start") return w.start_registration(label);
  if (action == "registration.skip") return w.skip_fiducial();
  if (action == "registration.accept") return w.accept_registration();
  if (action == "surface.start") return w.start_trace();
  if (action == "surface.finish") return w.finish_trace();
  if (action == "accuracy.start") return w.start_accuracy(label);
  if (action == "cancel") {
    w.cancel();
    return {};
  }
  return fail(Errc::invalid_argument, fmt::format("unknown workflow action '{}': pivot.start, pivot.finish, registration.start, registration.skip, "
                                                  "registration.accept, surface.start, surface.finish, accuracy.start or cancel",
                                                  action));
}

std::vector<nav::PlannedPoint> planned_fiducials(const Plan& plan) {
  std::vector<nav::PlannedPoint> out;
  for (const auto& f : plan.fiducials) out.push_back({f.label, f.p_lps_mm});
  return out;
}

std::vector<nav::PlannedPoint> planned_targets(const Plan& plan) {
  std::vector<nav::PlannedPoint> out;
  for (const auto& t : plan.targets) out.push_back({t.label, t.p_lps_mm});
  for (const auto& t : plan.trajectories) out.push_back({t.label, t.target_lps_mm});
  return out;
}

}  // namespace ignav::cli
