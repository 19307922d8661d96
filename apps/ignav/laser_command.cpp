// SPDX-License-Identifier: BSD-3-Clause
// ignav laser profile: a laser-stripe image triangulated on its calibrated light plane (tasks/laser.hpp).
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/laser.hpp"

namespace ignav::cli {

namespace {
struct ProfileCommand : tasks::LaserProfileOptions {
  Common common;
};
}  // namespace

void add_laser_command(CLI::App& app, int& exit_code) {
  auto* laser = app.add_subcommand("laser", "laser triangulation: a stripe image's profile on the calibrated light plane");
  laser->require_subcommand(1);
  auto* cmd = laser->add_subcommand("profile", "one image's laser stripe as 3D points in the camera's frame");
  auto p = std::make_shared<ProfileCommand>();
  cmd->add_option("--calibration", p->calibration, "the camera and light plane (ignav calibrate laser-plane -o)")->required();
  cmd->add_option("--image", p->image, "the image with the laser on")->required();
  cmd->add_option("--background", p->background, "the same view with the laser off (default: each column's median)");
  cmd->add_option("-o,--output", p->out, "the points, camera frame mm (.xyz)");
  cmd->add_option("--stripe-width-px", p->stripe.width_px, "the stripe's expected width")->check(finite_range(0.5, 100))->capture_default_str();
  add_common(*cmd, p->common);
  cmd->callback([p, &exit_code] {
    conclude("laser profile", tasks::laser_profile(*p), p->common, exit_code, [](const nlohmann::json& r) {
      fmt::print("{} points from {} columns ({} weak, {} too wide, {} with a reflection; {} saturated), {:.1f} to {:.1f} mm deep{}\n",
                 r["points"].get<std::size_t>(), r["columns_searched"].get<int>(), r["weak"].get<int>(), r["wide"].get<int>(), r["double_peaks"].get<int>(),
                 r["saturated"].get<std::size_t>(), r["depth_mm"]["min"].get<double>(), r["depth_mm"]["max"].get<double>(),
                 r["output"].get<std::string>().empty() ? "" : "; wrote " + r["output"].get<std::string>());
    });
  });
}

}  // namespace ignav::cli
