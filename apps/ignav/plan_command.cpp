// SPDX-License-Identifier: BSD-3-Clause
// `ignav plan CT`: the planner in the browser. The CT (DICOM folder, NRRD, NIfTI, MHA) is read
// here and served to the page with the plan; the page places fiducials, targets and trajectories
// and posts the plan back, which is saved as Slicer markups.
#include <mutex>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/viewer/content.hpp"
#include "ignav/viewer/protocol.hpp"
#include "viewer.hpp"

namespace ignav::cli {
namespace {

struct PlanArgs {
  std::filesystem::path ct;
  std::filesystem::path plan = "plan.mrk.json";
  ViewerOptions viewer;
  Common common;
};

int run_plan(const PlanArgs& args) {
  if (!args.plan.string().ends_with(".mrk.json"))
    return report("plan", {Errc::invalid_argument, fmt::format("--plan {}: the plan is saved as Slicer markups, so its name must end in .mrk.json",
                                                               args.plan.string())});
  const auto web_dir = find_web_dir(args.viewer.web_dir);
  if (!web_dir) return report("plan", web_dir.error());
  auto volume = io::read_volume(args.ct);
  if (!volume) return report("plan", volume.error());
  auto served = viewer::serve_volume(*volume, args.ct.filename().string(), args.viewer.max_view_voxels);
  if (!served) return report("plan", served.error());
  if (auto existing = io::read_plan(args.plan); !existing) return report("plan", existing.error());

  const auto plan_path = std::filesystem::absolute(args.plan);
  std::mutex file_mutex;  // saves come from the I/O thread, one page or several
  std::vector<streaming::web::Route> routes;
  using streaming::web::Request;
  using streaming::web::Response;
  routes.push_back({"GET", "/api/session", [&](const Request&) {
                      std::lock_guard lock(file_mutex);
                      auto plan = io::read_plan(plan_path);
                      if (!plan) return Response::error(500, plan.error().message);
                      nlohmann::json session = {{"mode", "plan"}, {"ct", served->description}, {"plan_path", plan_path.string()},
                                                {"plan", viewer::plan_to_json(*plan)}};
                      return Response::json(session.dump());
                    }});
  routes.push_back({"GET", "/api/volume.nii", [&](const Request&) { return Response::bytes(served->nifti, "application/octet-stream"); }});
  viewer::SurfaceServer surfaces(*volume);
  routes.push_back({"GET", "/api/isosurface", [&](const Request& r) { return surfaces.get(r.query); }});
  routes.push_back({"POST", "/api/plan", [&](const Request& request) {
                      const auto doc = nlohmann::json::parse(request.body, nullptr, false);
                      if (doc.is_discarded()) return Response::error(400, "the plan is not valid JSON");
                      auto plan = viewer::plan_from_json(doc);
                      if (!plan) return Response::error(400, plan.error().message);
                      std::lock_guard lock(file_mutex);
                      if (auto ok = io::write_plan(plan_path, *plan); !ok) return Response::error(500, ok.error().message);
                      if (!args.common.quiet)
                        fmt::print(stderr, "plan: saved {} fiducials, {} targets and {} trajectories to {}\n", plan->fiducials.size(),
                                   plan->targets.size(), plan->trajectories.size(), plan_path.string());
                      return Response::json(nlohmann::json{{"saved", plan_path.string()},
                                                           {"fiducials", plan->fiducials.size()},
                                                           {"targets", plan->targets.size()},
                                                           {"trajectories", plan->trajectories.size()}}
                                                .dump());
                    }});

  const bool quiet = args.common.quiet;
  auto server = streaming::web::WebServer::start(web_server_options(args.viewer, *web_dir), std::move(routes),
                                                 [quiet](const auto& e) { log_web_event(e, quiet); });
  if (!server) return report("plan", server.error());
  const std::string url = fmt::format("http://{}:{}/", args.viewer.bind_address == "0.0.0.0" ? "127.0.0.1" : args.viewer.bind_address,
                                      (*server)->port());
  if (args.common.json) {
    print_json({{"url", url}, {"port", (*server)->port()}, {"plan_path", plan_path.string()}});
  } else {
    fmt::print("planner: {}  (CT {}, plan {})\nPress Ctrl-C to stop.\n", url, args.ct.string(), plan_path.string());
  }
  std::fflush(stdout);
  run_until_stopped(args.viewer.exit_after_s);
  (*server)->stop();
  return kOk;
}

}  // namespace

void add_plan_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlanArgs>();
  auto* cmd = app.add_subcommand("plan", "plan on a CT in the browser: fiducials, targets and trajectories, saved as Slicer markups");
  cmd->add_option("CT", args->ct, "the CT: a DICOM folder, NRRD, NIfTI or MHA")->required();
  cmd->add_option("--plan", args->plan, "the plan file (.mrk.json), read if it exists and written on save")->capture_default_str();
  add_viewer_options(*cmd, args->viewer);
  add_common(*cmd, args->common);
  cmd->callback([args, &exit_code] { exit_code = run_plan(*args); });
}

}  // namespace ignav::cli
