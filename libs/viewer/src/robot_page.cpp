// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/viewer/robot_page.hpp"

#include <cmath>

#include <fmt/format.h>

#include "ignav/viewer/protocol.hpp"

namespace ignav::viewer {

using streaming::web::Request;
using streaming::web::Response;

namespace {

Result<Eigen::Vector3d> point_in(const nlohmann::json& doc, const char* key) {
  if (!doc.contains(key) || !doc[key].is_array() || doc[key].size() != 3)
    return fail(Errc::invalid_argument, fmt::format("\"{}\" must be [x, y, z] in LPS mm", key));
  Eigen::Vector3d p;
  for (std::size_t a = 0; a < 3; ++a) {
    const auto& v = doc[key][a];
    if (!v.is_number() || !std::isfinite(v.get<double>())) return fail(Errc::invalid_argument, fmt::format("\"{}\" must hold three finite numbers", key));
    p[static_cast<int>(a)] = v.get<double>();
  }
  return p;
}

Response error_response(const Error& e) {
  switch (e.code) {
    case Errc::invalid_argument: return Response::error(400, e.message);
    case Errc::not_found: return Response::error(404, e.message);
    case Errc::device: return Response::error(409, e.message);
    case Errc::ill_conditioned: return Response::error(422, e.message);
    case Errc::timeout: return Response::error(504, e.message);
    default: return Response::error(500, e.message);
  }
}

/// The request's path, checked, or the 400 that says why not.
Result<Trajectory> path_of(const Request& r) {
  const auto doc = nlohmann::json::parse(r.body, nullptr, false);
  if (doc.is_discarded()) return fail(Errc::invalid_argument, "the path is not valid JSON");
  return trajectory_from_json(doc);
}

}  // namespace

Result<Trajectory> trajectory_from_json(const nlohmann::json& doc) {
  if (!doc.is_object()) return fail(Errc::invalid_argument, "the path must be a JSON object {\"label\", \"entry_lps_mm\", \"target_lps_mm\"}");
  if (!doc.contains("label") || !doc["label"].is_string() || doc["label"].get<std::string>().empty())
    return fail(Errc::invalid_argument, "the path needs a \"label\" (a non-empty string)");
  auto entry = point_in(doc, "entry_lps_mm");
  if (!entry) return std::unexpected(entry.error());
  auto target = point_in(doc, "target_lps_mm");
  if (!target) return std::unexpected(target.error());
  return Trajectory{doc["label"].get<std::string>(), *entry, *target};
}

std::vector<streaming::web::Route> robot_routes(tasks::RobotWorkflow& flow, double radius_mm, double length_mm) {
  tasks::RobotWorkflow* f = &flow;
  std::vector<streaming::web::Route> out;
  out.push_back({"POST", "/api/robot/detect", [f, radius_mm, length_mm](const Request&) {
                   auto r = f->detect();
                   if (!r) return error_response(r.error());
                   return Response::json(robot_detection_json(*r, f->model().size(), radius_mm, length_mm).dump());
                 }});
  for (const bool move : {false, true})
    out.push_back({"POST", move ? "/api/robot/align" : "/api/robot/check", [f, move](const Request& request) {
                     auto path = path_of(request);
                     if (!path) return error_response(path.error());
                     auto c = move ? f->align(*path) : f->check(*path);
                     if (!c) return error_response(c.error());
                     return Response::json(path_check_json(*c).dump());
                   }});
  out.push_back({"POST", "/api/robot/rescan", [f](const Request&) {
                   auto r = f->rescan();
                   if (!r) return error_response(r.error());
                   return Response::json(rescan_json(*r).dump());
                 }});
  out.push_back({"GET", "/api/robot/state", [f](const Request&) { return Response::json(robot_state_json(f->state()).dump()); }});
  return out;
}

}  // namespace ignav::viewer
