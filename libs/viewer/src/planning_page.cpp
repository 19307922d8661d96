// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/viewer/planning_page.hpp"

#include <mutex>

#include <fmt/format.h>

#include "ignav/io/plan_io.hpp"
#include "ignav/viewer/content.hpp"
#include "ignav/viewer/protocol.hpp"

namespace ignav::viewer {

using streaming::web::Request;
using streaming::web::Response;

struct PlanningPage::Impl {
  const Volume& volume;
  ServedVolume served;
  SurfaceServer surfaces;
  std::filesystem::path plan_path;
  mutable std::mutex file_mutex;  ///< saves come from the I/O thread, one page or several
  Impl(const Volume& v, ServedVolume s, std::filesystem::path p) : volume(v), served(std::move(s)), surfaces(v), plan_path(std::move(p)) {}
};

PlanningPage::PlanningPage(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PlanningPage::~PlanningPage() = default;

Result<std::unique_ptr<PlanningPage>> PlanningPage::create(const Volume& volume, const std::string& name, const std::filesystem::path& plan_path,
                                                           std::size_t max_view_voxels) {
  if (!plan_path.string().ends_with(".mrk.json"))
    return fail(Errc::invalid_argument,
                fmt::format("--plan {}: the plan is saved as Slicer markups, so its name must end in .mrk.json", plan_path.string()));
  auto served = serve_volume(volume, name, max_view_voxels);
  if (!served) return std::unexpected(served.error());
  if (auto existing = io::read_plan(plan_path); !existing) return std::unexpected(existing.error());
  return std::unique_ptr<PlanningPage>(new PlanningPage(std::make_unique<Impl>(volume, std::move(*served), std::filesystem::absolute(plan_path))));
}

const std::filesystem::path& PlanningPage::plan_path() const { return impl_->plan_path; }

Result<Plan> PlanningPage::plan() const {
  std::lock_guard lock(impl_->file_mutex);
  return io::read_plan(impl_->plan_path);
}

std::vector<streaming::web::Route> PlanningPage::routes(std::string mode, nlohmann::json extra, std::function<void(const Plan&)> on_saved) {
  Impl* p = impl_.get();
  std::vector<streaming::web::Route> out;
  out.push_back({"GET", "/api/session", [p, mode, extra](const Request&) {
                   std::lock_guard lock(p->file_mutex);
                   auto plan = io::read_plan(p->plan_path);
                   if (!plan) return Response::error(500, plan.error().message);
                   nlohmann::json session = {{"mode", mode}, {"ct", p->served.description}, {"plan_path", p->plan_path.string()}, {"plan", plan_to_json(*plan)}};
                   if (extra.is_object()) session.update(extra);
                   return Response::json(session.dump());
                 }});
  out.push_back({"GET", "/api/volume.nii", [p](const Request&) { return Response::bytes(p->served.nifti, "application/octet-stream"); }});
  out.push_back({"GET", "/api/isosurface", [p](const Request& r) { return p->surfaces.get(r.query); }});
  out.push_back({"POST", "/api/plan", [p, on_saved](const Request& request) {
                   const auto doc = nlohmann::json::parse(request.body, nullptr, false);
                   if (doc.is_discarded()) return Response::error(400, "the plan is not valid JSON");
                   auto plan = plan_from_json(doc);
                   if (!plan) return Response::error(400, plan.error().message);
                   {
                     std::lock_guard lock(p->file_mutex);
                     if (auto ok = io::write_plan(p->plan_path, *plan); !ok) return Response::error(500, ok.error().message);
                   }
                   if (on_saved) on_saved(*plan);
                   return Response::json(nlohmann::json{{"saved", p->plan_path.string()},
                                                        {"fiducials", plan->fiducials.size()},
                                                        {"targets", plan->targets.size()},
                                                        {"trajectories", plan->trajectories.size()}}
                                             .dump());
                 }});
  return out;
}

}  // namespace ignav::viewer
