// SPDX-License-Identifier: BSD-3-Clause
// ignav drr: radiographs of a CT for each view of a C-arm geometry (tasks/xray.hpp).
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/xray.hpp"

namespace ignav::cli {

namespace {
struct DrrCommand : tasks::DrrTaskOptions {
  Common common;
};
}  // namespace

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
