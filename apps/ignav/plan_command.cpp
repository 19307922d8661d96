// SPDX-License-Identifier: BSD-3-Clause
// `ignav plan CT`: the planner in the browser. The CT (DICOM folder, NRRD, NIfTI, MHA) is read
// here and served to the page with the plan; the page places fiducials, targets and trajectories
// and posts the plan back, which is saved as Slicer markups.
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/viewer/planning_page.hpp"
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
  if (auto web_dir = find_web_dir(args.viewer.web_dir); !web_dir) return report("plan", web_dir.error());  // before reading the CT
  auto volume = io::read_volume(args.ct);
  if (!volume) return report("plan", volume.error());
  auto page = viewer::PlanningPage::create(*volume, args.ct.filename().string(), args.plan, args.viewer.max_view_voxels);
  if (!page) return report("plan", page.error());
  const auto& plan_path = (*page)->plan_path();
  auto routes = (*page)->routes("plan", nlohmann::json::object(), [&args, &plan_path](const Plan& plan) {
    if (!args.common.quiet)
      fmt::print(stderr, "plan: saved {} fiducials, {} targets and {} trajectories to {}\n", plan.fiducials.size(), plan.targets.size(),
                 plan.trajectories.size(), plan_path.string());
  });

  return serve_page("plan", args.viewer, std::move(routes), args.common, {{"plan_path", plan_path.string()}}, "planner",
                    fmt::format("(CT {}, plan {})", args.ct.string(), plan_path.string()));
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
