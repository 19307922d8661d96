// SPDX-License-Identifier: BSD-3-Clause
// ignav drr: radiographs of a CT for each view of a C-arm geometry (tasks/xray.hpp).
// ignav register xray: the CT registered to those radiographs (--view: followed in the page).
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/summaries.hpp"
#include "ignav/tasks/xray.hpp"
#include "ignav/tasks/xray_workflow.hpp"
#include "ignav/viewer/xray_page.hpp"
#include "viewer.hpp"

namespace ignav::cli {

namespace {
struct DrrCommand : tasks::DrrTaskOptions {
  Common common;
};
struct XrayCommand : tasks::XrayRegistrationTaskOptions {
  std::string metric = "go";
  bool view = false;
  ViewerOptions viewer;
  Common common;
};
struct SpineXrayCommand : tasks::SpineXrayTaskOptions {
  std::string vertebrae = "L2-L4";
  double spacing_mm = 1.0;
  int size = 512;
  double pixel_mm = 0.6;
  Common common;
};
const auto print_registration = [](const nlohmann::json& r) { fmt::print("{}", tasks::register_xray_summary(r)); };

/// --view: the registration on its own thread, started when the page opens, the page following it
/// until Ctrl-C or --exit-after (which stop a registration still running); then its report.
void register_with_page(XrayCommand& x, int& exit_code) {
  auto flow = tasks::XrayWorkflow::create(x);
  if (!flow) {
    exit_code = report("register xray", flow.error());
    return;
  }
  auto routes = viewer::xray_routes(**flow, x.ct.filename().string(), x.viewer.max_view_voxels);
  if (!routes) {
    exit_code = report("register xray", routes.error());
    return;
  }
  exit_code = serve_page("register xray", x.viewer, std::move(*routes), x.common, {}, "X-ray registration", "(it starts when the page opens)");
  (*flow)->stop();
  conclude("register xray", (*flow)->wait(), x.common, exit_code, print_registration);
}

}  // namespace

void add_xray_registration(CLI::App& reg, int& exit_code) {
  auto* cmd = reg.add_subcommand("xray", "register a CT to radiographs (3D-2D: CMA-ES over a pyramid of DRRs, all views at once)");
  auto x = std::make_shared<XrayCommand>();
  cmd->add_option("--ct", x->ct, "the CT: a DICOM folder, NRRD, NIfTI or MHA")->required();
  cmd->add_option("--geometry", x->geometry, "the views, each naming its radiograph (docs/xray.md)")->required();
  cmd->add_option("--init", x->init, "T_carm_ct to start from, 4x4 text (default: the CT's centre at the views' isocentre)");
  cmd->add_option("--metric", x->metric, "go | gc | ncc: the similarity after the global stage (which uses gc)")->check(CLI::IsMember({"go", "gc", "ncc"}))
      ->capture_default_str();
  cmd->add_option("--search-mm", x->registration.search_mm, "the global stage's spread per axis")->check(finite_range(0, 500, true))->capture_default_str();
  cmd->add_option("--search-deg", x->registration.search_deg, "the same for the rotations")->check(finite_range(0, 180, true))->capture_default_str();
  cmd->add_option("--levels", x->registration.levels, "the pyramid's factors, coarse to fine (default: by the views' size, the global stage on about 64 pixels: 2,1 at 128, 8,4 at 512)")->delimiter(',');
  cmd->add_option("-o,--output", x->out, "the folder for T_carm_ct.txt and the overlays")->capture_default_str();
  cmd->add_option("--component", x->component, "a known component's closed mesh (STL, PLY, VTK, OBJ), registered after the CT");
  cmd->add_option("--component-init", x->component_init, "T_carm_component to start from (default: located from the images)");
  cmd->add_option("--component-mu", x->component_mu_per_mm, "the component's attenuation, 1/mm (titanium)")->check(finite_range(0, 100, true))->capture_default_str();
  cmd->add_flag("--view", x->view, "follow it in the browser: the radiographs with the model's edges at the start and the best pose, the guide on the CT");
  add_viewer_options(*cmd, x->viewer);
  add_common(*cmd, x->common);
  cmd->footer("Example:\n  ignav sim spine-xray -o spine/\n  ignav register xray --ct spine/ct.nrrd --geometry spine/geometry.json --component spine/drill_guide.stl --view");
  cmd->callback([x, &exit_code] {
    x->registration.metric = x->metric == "gc" ? xray::Metric::gradient_correlation : x->metric == "ncc" ? xray::Metric::ncc : xray::Metric::gradient_orientation;
    if (!x->common.json && !x->common.quiet)
      x->registration.progress = [](const xray::SearchProgress& p) {
        if (p.level_done()) fmt::print(stderr, "level 1/{}: similarity {:.4f} after {} DRR sets\n", p.factor, p.similarity, p.evaluations);
      };
    if (x->view) return register_with_page(*x, exit_code);
    conclude("register xray", tasks::register_xray(*x), x->common, exit_code, print_registration);
  });
}

void add_spine_xray(CLI::App& sim_cmd, int& exit_code) {
  auto* cmd = sim_cmd.add_subcommand("spine-xray", "a spine phantom's CT and plan, a drill guide on a trajectory, and simulated C-arm radiographs of both, "
                                                   "with the truth");
  auto x = std::make_shared<SpineXrayCommand>();
  cmd->add_option("-o,--output", x->out, "the folder")->required();
  cmd->add_option("--vertebrae", x->vertebrae, "which vertebrae, T1 to L5")->capture_default_str();
  cmd->add_option("--spacing-mm", x->spacing_mm, "the CT's voxels (isotropic)")->check(finite_range(0.2, 10))->capture_default_str();
  cmd->add_option("--views", x->view_angles_deg, "the C-arm's angles (0 AP, 90 lateral)")->delimiter(',')->capture_default_str();
  cmd->add_option("--size", x->size, "the detector's pixels per side")->check(CLI::Range(8, 4096))->capture_default_str();
  cmd->add_option("--pixel-mm", x->pixel_mm, "the detector's pixel")->check(finite_range(0.05, 10))->capture_default_str();
  cmd->add_option("--guide-on", x->guide_on, "the trajectory the drill guide stands on (default: the middle vertebra's; none: no guide)");
  cmd->add_option("--photons", x->exposure.photons_per_pixel, "the dose: photons per pixel unattenuated")->check(finite_range(1, 1e9))->capture_default_str();
  cmd->add_option("--offset-mm", x->offset_mm, "the CT's offset from the isocentre")->check(finite_range(0, 200))->capture_default_str();
  cmd->add_option("--offset-deg", x->offset_deg, "and its turn")->check(finite_range(0, 90))->capture_default_str();
  cmd->add_option("--seed", x->exposure.seed, "the noise's seed")->capture_default_str();
  add_common(*cmd, x->common);
  cmd->callback([x, &exit_code] {
    auto range = tasks::parse_vertebra_range(x->vertebrae);
    if (!range) {
      exit_code = report("sim spine-xray", range.error());
      return;
    }
    std::tie(x->phantom.first, x->phantom.last) = *range;
    x->phantom.spacing_mm = Eigen::Vector3d::Constant(x->spacing_mm);
    x->geometry.size_px = {x->size, x->size};
    x->geometry.pixel_mm = {x->pixel_mm, x->pixel_mm};
    conclude("sim spine-xray", tasks::simulate_spine_xray(*x), x->common, exit_code, [](const nlohmann::json& r) { fmt::print("{}", tasks::spine_xray_summary(r)); });
  });
}

void add_drr_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("drr", "digitally reconstructed radiographs of a CT, one per view of a C-arm geometry file");
  auto d = std::make_shared<DrrCommand>();
  cmd->add_option("--ct", d->ct, "the CT: a DICOM folder, NRRD, NIfTI or MHA")->required();
  cmd->add_option("--geometry", d->geometry, "the C-arm's views (JSON, docs/xray.md)")->required();
  cmd->add_option("--pose", d->pose, "T_carm_ct: 4x4 text, CT patient mm to C-arm mm")->required();
  cmd->add_option("-o,--output", d->out, "the folder for <view>.nrrd and geometry.json")->required();
  cmd->add_option("--step-mm", d->drr.step_mm, "trilinear samples this far apart along each ray (0: every voxel plane, bilinear in the plane)")->check(finite_range(0, 100))->capture_default_str();
  cmd->add_option("--mu-water", d->mu_water_per_mm, "water's attenuation, 1/mm")->check(finite_range(0, 10, true))->capture_default_str();
  add_common(*cmd, d->common);
  cmd->footer("Example:\n  ignav drr --ct spine.nrrd --geometry carm.json --pose T_carm_ct.txt -o drr/");
  cmd->callback([d, &exit_code] {
    ProgressBar bar("views", d->common);
    d->progress = [&bar](double f) { bar.update(f); };
    conclude("drr", tasks::render_drrs(*d), d->common, exit_code, [](const nlohmann::json& r) { fmt::print("{}", tasks::render_drrs_summary(r)); });
  });
}

}  // namespace ignav::cli
