// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/viewer/xray_page.hpp"

#include <charconv>
#include <memory>
#include <string_view>

#include <fmt/format.h>

#include "ignav/viewer/content.hpp"
#include "ignav/viewer/protocol.hpp"

namespace ignav::viewer {

using streaming::web::Request;
using streaming::web::Response;

namespace {

/// The value of `key` in an undecoded query (`a=1&b=2`), or nothing.
std::optional<std::string_view> query_value(std::string_view query, std::string_view key) {
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (pair.size() > key.size() && pair.substr(0, key.size()) == key && pair[key.size()] == '=') return pair.substr(key.size() + 1);
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

}  // namespace

Result<std::pair<std::size_t, bool>> parse_overlay_query(const std::string& query, std::size_t views) {
  if (views == 0) return fail(Errc::invalid_argument, "there are no views");
  const auto view = query_value(query, "view");
  std::size_t index = 0;
  const auto parsed = view ? std::from_chars(view->data(), view->data() + view->size(), index) : std::from_chars_result{};
  if (!view || view->empty() || parsed.ec != std::errc() || parsed.ptr != view->data() + view->size() || index >= views)
    return fail(Errc::invalid_argument, fmt::format("the overlay needs view=INDEX, a whole number from 0 to {} (the query was '{}')", views - 1, query));
  const auto at = query_value(query, "at").value_or("best");
  if (at != "start" && at != "best") return fail(Errc::invalid_argument, fmt::format("at={}: expected start or best", at));
  return std::pair{index, at == "start"};
}

Result<std::vector<streaming::web::Route>> xray_routes(tasks::XrayWorkflow& flow, const std::string& ct_name, std::size_t max_view_voxels) {
  auto served = serve_volume(flow.inputs().ct, ct_name, max_view_voxels);
  if (!served) return std::unexpected(served.error());
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : flow.inputs().views) views.push_back({{"name", v.view.name}, {"columns", v.image.columns}, {"rows", v.image.rows}});
  const auto session = std::make_shared<const std::string>(
      nlohmann::json{{"mode", "xray"},
                     {"ct", served->description},
                     {"plan", plan_to_json(Plan{})},
                     {"xray", {{"views", views}, {"component", flow.inputs().component.has_value()}}}}
          .dump());
  const auto surfaces = std::make_shared<SurfaceServer>(flow.inputs().ct);
  const auto nifti = served->nifti;
  tasks::XrayWorkflow* f = &flow;
  std::vector<streaming::web::Route> out;
  out.push_back({"GET", "/api/session", [session](const Request&) { return Response::bytes(session, "application/json"); }});
  out.push_back({"GET", "/api/volume.nii", [nifti](const Request&) { return Response::bytes(nifti, "application/octet-stream"); }});
  out.push_back({"GET", "/api/isosurface", [surfaces](const Request& r) { return surfaces->get(r.query); }});
  out.push_back({"GET", "/api/xray/state", [f](const Request&) {
                   f->start();
                   return Response::json(xray_state_json(f->state()).dump());
                 }});
  out.push_back({"GET", "/api/xray/overlay", [f](const Request& r) {
                   const auto asked = parse_overlay_query(r.query, f->inputs().views.size());
                   if (!asked) return Response::error(400, asked.error().message);
                   auto png = f->overlay(asked->first, asked->second);
                   if (!png) return Response::error(500, png.error().message);
                   return Response::bytes(std::make_shared<const std::string>(std::move(*png)), "image/png");
                 }});
  out.push_back({"GET", "/api/xray/component", [f](const Request&) {
                   auto mesh = f->component_in_ct();
                   if (!mesh) return Response::error(404, mesh.error().message);
                   return Response::bytes(std::make_shared<const std::string>(encode_mesh(*mesh)), "application/octet-stream");
                 }});
  return out;
}

}  // namespace ignav::viewer
