// SPDX-License-Identifier: BSD-3-Clause
// ignav drr: radiographs of a CT for each view of a C-arm geometry (tasks/xray.hpp).
// ignav register xray: the CT registered to those radiographs.
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/xray.hpp"

namespace ignav::cli {

namespace {
struct DrrCommand : tasks::DrrTaskOptions {
  Common common;
};
struct XrayCommand : tasks::XrayRegistrationTaskOptions {
  std::string metric = "go";
  Common common;
};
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
  cmd->add_option("--levels", x->registration.levels, "the pyramid's factors, coarse to fine")->capture_default_str();
  cmd->add_option("-o,--output", x->out, "the folder for T_carm_ct.txt and the overlays")->capture_default_str();
  add_common(*cmd, x->common);
  cmd->callback([x, &exit_code] {
    x->registration.metric = x->metric == "gc" ? xray::Metric::gradient_correlation : x->metric == "ncc" ? xray::Metric::ncc : xray::Metric::gradient_orientation;
    if (!x->common.json && !x->common.quiet)
      x->registration.progress = [](int factor, int evaluations, double s) { fmt::print(stderr, "level 1/{}: similarity {:.4f} after {} DRR sets\n", factor, s, evaluations); };
    conclude("register xray", tasks::register_xray(*x), x->common, exit_code, [](const nlohmann::json& r) {
      fmt::print("T_carm_ct found in {:.1f} s ({} DRR sets): mean {} {:.4f}; wrote {}\n", r["seconds"].get<double>(), r["evaluations"].get<int>(),
                 r["metric"].get<std::string>(), r["similarity"]["mean"].get<double>(), r["transform"].get<std::string>());
      for (const auto& o : r["overlays"]) fmt::print("overlay: {}\n", o.get<std::string>());
    });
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
    conclude("drr", tasks::render_drrs(*d), d->common, exit_code, [](const nlohmann::json& r) {
      for (const auto& v : r["views"])
        fmt::print("{}: {}x{} in {:.3f} s, line integrals up to {:.2f} -> {}\n", v["name"].get<std::string>(), v["columns"].get<int>(),
                   v["rows"].get<int>(), v["seconds"].get<double>(), v["max"].get<double>(), v["file"].get<std::string>());
      fmt::print("geometry: {}\n", r["geometry"].get<std::string>());
    });
  });
}

}  // namespace ignav::cli
