// SPDX-License-Identifier: BSD-3-Clause
// ignav detect fiducials: the needle holder's beads in a CT, matched to its model (tasks/detect.hpp).
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/detect.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct FiducialsCommand : tasks::DetectFiducialsOptions {
  bool six_connected = false;
  bool single_stage = false;
  Common common;
};

void print_fiducials(const json& r) {
  fmt::print("{} of the model's {} beads matched among {} candidates: RMS {:.3f} mm; the next labelling {} beads at {:.3f} mm ({:.2f} s)\n",
             r["matched"].get<std::size_t>(), r["model_points"].get<std::size_t>(), r["beads_lps_mm"].size(), r["rms_mm"].get<double>(),
             r["second_best"]["matched"].get<std::size_t>(), r["second_best"]["rms_mm"].get<double>(), r["seconds"].get<double>());
  const auto& T = r["T_image_model"];
  fmt::print("T_image_model translation ({:.3f}, {:.3f}, {:.3f}) mm\n", T[3].get<double>(), T[7].get<double>(), T[11].get<double>());
  const auto& d = r["detection"];
  fmt::print("detection: {} components at {:g} HU ({} certain at {:g} HU); refused {} too large, {} too long, {} too small\n",
             d["components"].get<std::size_t>(), d["low_threshold_hu"].get<double>(), d["certain"].get<std::size_t>(),
             d["high_threshold_hu"].get<double>(), d["too_large"].get<std::size_t>(), d["too_long"].get<std::size_t>(),
             d["too_small"].get<std::size_t>());
  for (const auto& w : r["warnings"]) fmt::print("warning: {}\n", w.get<std::string>());
}

}  // namespace

void add_detect_command(CLI::App& app, int& exit_code) {
  auto* detect = app.add_subcommand("detect", "find fiducials in images");
  detect->require_subcommand(1);
  auto* fiducials = detect->add_subcommand("fiducials", "a needle holder's metal beads in a CT, matched to its model, with the pose");
  auto c = std::make_shared<FiducialsCommand>();
  fiducials->add_option("--ct", c->ct, "the CT: a DICOM folder, NRRD, NIfTI or MHA")->required();
  fiducials->add_option("--model", c->model, "the beads in the holder's frame: x y z text or Slicer markups (mm)")->required();
  fiducials->add_option("--diameter-mm", c->detection.diameter_mm, "the beads' diameter")->check(finite_range(0, 50, true))->capture_default_str();
  fiducials->add_option("--high-hu", c->detection.high_threshold_hu, "certain beads: over the whole volume")->check(finite_range(-2000, 1e6))->capture_default_str();
  fiducials->add_option("--low-hu", c->detection.low_threshold_hu, "every candidate, near the certain beads")->check(finite_range(-2000, 1e6))->capture_default_str();
  fiducials->add_flag("--single-stage", c->single_stage, "the low threshold over the whole volume instead");
  fiducials->add_option("--min-voxels", c->detection.min_voxels, "fewest voxels a bead leaves (0: from the diameter and the voxels)");
  fiducials->add_option("--max-voxels", c->detection.max_voxels, "most voxels a bead leaves (0: from the diameter and the voxels)");
  fiducials->add_flag("--six-connected", c->six_connected, "voxels touch by faces only (default: by corners too)");
  fiducials->add_option("--tolerance-mm", c->tolerance_mm, "how far a bead may lie from where the match puts it")->check(finite_range(0, 20, true))->capture_default_str();
  fiducials->add_option("--min-matched", c->min_matched, "refuse a match of fewer beads")->check(finite_range(3, 1e6))->capture_default_str();
  add_common(*fiducials, c->common);
  fiducials->footer("Example:\n  ignav detect fiducials --ct scan/ --model holder_beads.txt --json");
  fiducials->callback([c, &exit_code] {
    c->detection.two_stage = !c->single_stage;
    c->detection.connectivity = c->six_connected ? imaging::Connectivity::faces : imaging::Connectivity::all;
    c->detection.roi_margin_mm = 0;  // the model's extent
    conclude("detect fiducials", tasks::detect_fiducials(*c), c->common, exit_code, print_fiducials);
  });
}

}  // namespace ignav::cli
