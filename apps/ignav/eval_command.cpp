// SPDX-License-Identifier: BSD-3-Clause
// ignav eval: the seed's evaluation protocols, runnable by anyone.
//   tracking-accuracy  the teaching paper's 27-location TRE experiment (paper's method vs ignav's)
//   tracking-rate      N transforms of a moving tool, timestamped in memory, written at the end
//   tre-map            per-vertex TRE of a registration, as a heat map
//   registration-mc    the touch-based study's cross-validation of paired-point registration
//   needle-robot       the needle-placement study's validation: 3 groups x home + 3 known positions
//   xray-capture       the 3D-2D registration's success rate against the initial offset
//   xray-robot         the X-ray guided robot study: hand-eye by KC-Reg, 17 trajectories, vs tracking
#include <unistd.h>

#include <iostream>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/experiments/evaluations.hpp"
#include "ignav/experiments/needle_robot_eval.hpp"
#include "ignav/experiments/summaries.hpp"
#include "ignav/experiments/xray_eval.hpp"
#include "ignav/experiments/xray_robot_eval.hpp"
#include "ignav/sim/accuracy_experiment.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

// ------------------------------------------------------------------------------------------------
// eval tracking-accuracy
// ------------------------------------------------------------------------------------------------

struct AccuracyCommand : experiments::TrackingAccuracyOptions {
  Common common;
};

/// Live: the user places the two plates at each location and presses Enter.
Result<void> wait_for_placement(const sim::AccuracyLocation& where) {
  fmt::print(stderr, "Place the plates at {} (row {}, column {}, {:g} mm above the table), hold still, press Enter: ", where.name(),
             where.row + 1, static_cast<char>('a' + where.column), where.height_mm);
  std::string line;
  if (!std::getline(std::cin, line)) return fail(Errc::device, "stdin closed before every location was measured");
  return {};
}


struct RateCommand : experiments::TrackingRateOptions {
  std::string size = "640x480";
  Common common;
};

struct TreMapCommand : experiments::TreMapOptions {
  Common common;
};

struct McCommand : experiments::RegistrationMcOptions {
  Common common;
};

void add_accuracy(CLI::App& eval, int& exit_code) {
  auto* accuracy = eval.add_subcommand("tracking-accuracy", "TRE of two markers 100 mm apart at 27 locations, paper's method vs ignav");
  auto a = std::make_shared<AccuracyCommand>();
  accuracy->add_option("--camera", a->camera, "sim | INDEX | DEVICE (live: you place the plates at each prompt)")->capture_default_str();
  accuracy->add_option("--intrinsics", a->intrinsics, "camera.yml (live camera)");
  accuracy->add_option("--size", a->size, "sim: WIDTHxHEIGHT")->capture_default_str();
  accuracy->add_option("--frames", a->frames, "frames per location (ignav averages them; the paper's method uses the first)")->check(finite_range(1, 1e7))
      ->capture_default_str();
  accuracy->add_option("--seed", a->seed, "noise and target seed")->capture_default_str();
  add_common(*accuracy, a->common);
  accuracy->footer(
      "The objects: plate A carries markers 0 (y = +35 mm) and 1 (y = -35 mm), plate B markers 2 and 3,\n"
      "DICT_4X4_50, 50 mm squares; the plates' centres 100 mm apart along x. The paper's method uses\n"
      "markers 0 and 2 alone. Print them with: ignav print marker --id N --size-mm 50 -o mN.png\n"
      "Example:\n  ignav eval tracking-accuracy            # simulation, seeded\n"
      "  ignav eval tracking-accuracy --camera 0 --intrinsics camera.yml");
  accuracy->callback([a, &exit_code] {
    ProgressBar bar("27 locations", a->common);
    a->progress = [&bar](double f) { bar.update(f); };
    a->wait_for_placement = wait_for_placement;
    conclude("eval tracking-accuracy", experiments::run_tracking_accuracy(*a), a->common, exit_code, [](const json& x) { fmt::print("{}", experiments::tracking_accuracy_summary(x)); });
  });
}

void add_tre_map(CLI::App& eval, int& exit_code) {
  auto* tre_map = eval.add_subcommand("tre-map", "per-vertex TRE of an estimated registration against the true one, as a heat map");
  auto m = std::make_shared<TreMapCommand>();
  tre_map->add_option("--model", m->model, "model mesh (STL, PLY, VTK, OBJ)")->required();
  tre_map->add_option("--estimated", m->estimated, "estimated T (4x4 text), mapping model points the same way as --true")->required();
  tre_map->add_option("--true", m->truth, "true T (4x4 text)")->required();
  tre_map->add_option("-o,--output", m->out, "the mesh with a TRE_mm point scalar (.vtk or .ply)")->required();
  add_common(*tre_map, m->common);
  tre_map->callback([m, &exit_code] {
    conclude("eval tre-map", experiments::run_tre_map(*m), m->common, exit_code, [](const json& r) { fmt::print("{}", experiments::tre_map_summary(r)); });
  });
}

void add_mc(CLI::App& eval, int& exit_code) {
  auto* mc = eval.add_subcommand("registration-mc", "paired-point registration's errors against the number of points, by Monte Carlo");
  auto q = std::make_shared<McCommand>();
  mc->add_option("--model", q->model, "candidate points from this mesh's vertices (default: an organ-sized ellipsoid)");
  mc->add_option("--candidates", q->candidates, "candidate points, spread over the model")->check(finite_range(3, 1e6))->capture_default_str();
  mc->add_option("--min-points", q->min_points, "fewest registration points")->check(finite_range(3, 1e6))->capture_default_str();
  mc->add_option("--max-points", q->max_points, "most registration points")->check(finite_range(3, 1e6))->capture_default_str();
  mc->add_option("--repetitions", q->repetitions, "per N")->check(finite_range(1, 1e7))->capture_default_str();
  mc->add_option("--fle-mm", q->fle_mm, "RMS fiducial localisation error")->check(finite_range(0, 100))->capture_default_str();
  mc->add_option("--seed", q->seed, "")->capture_default_str();
  mc->add_option("--plot", q->plot, "write the errors against N as a PNG");
  mc->add_option("-o,--output", q->csv, "write the table as CSV");
  add_common(*mc, q->common);
  mc->footer("Each repetition draws N of the candidates as fiducials, localises them with noise, registers, and measures TRE at\n"
             "the candidates left out (cross-validation). Example:\n  ignav eval registration-mc --fle-mm 0.5 --plot mc.png -o mc.csv");
  mc->callback([q, &exit_code] {
    ProgressBar bar("Monte Carlo", q->common);
    q->progress = [&bar](double f) { bar.update(f); };
    conclude("eval registration-mc", experiments::run_registration_mc(*q), q->common, exit_code,
             [](const json& x) { fmt::print("{}", experiments::registration_mc_summary(x)); });
  });
}

void add_rate(CLI::App& eval, int& exit_code) {
  auto* rate = eval.add_subcommand("tracking-rate", "rate and latency of N tracked transforms of a moving tool");
  auto r = std::make_shared<RateCommand>();
  rate->add_option("--camera", r->camera, "sim | INDEX | DEVICE | VIDEO")->capture_default_str();
  rate->add_option("--intrinsics", r->intrinsics, "camera.yml (live camera)");
  rate->add_option("--tools", r->tools, "tool definitions (sim: the README's Reference and Stylus)");
  rate->add_option("--size", r->size, "sim: WIDTHxHEIGHT")->capture_default_str();
  rate->add_option("--frames", r->frames, "transforms to acquire")->check(finite_range(1, 1e7))->capture_default_str();
  rate->add_flag("--filter", r->filter, "with the one-euro filter");
  rate->add_option("-o,--output", r->out, "write the transforms at the end (PLUS .igs.mha)");
  add_common(*rate, r->common);
  rate->footer("Example:\n  ignav eval tracking-rate --frames 1000 -o rate.igs.mha");
  rate->callback([r, &exit_code] {
    ProgressBar bar("tracking", r->common);
    r->progress = [&bar](double f) { bar.update(f); };
    auto size = parse_size(r->size);
    if (!size) {
      exit_code = report("eval tracking-rate", size.error());
      return;
    }
    r->image_size = *size;
    conclude("eval tracking-rate", experiments::run_tracking_rate(*r), r->common, exit_code, [](const json& x) { fmt::print("{}", experiments::tracking_rate_summary(x)); });
  });
}

struct NeedleRobotCommand : experiments::NeedleRobotEvalOptions {
  std::string size = "512x512";
  Common common;
};


void add_needle_robot(CLI::App& eval, int& exit_code) {
  auto* cmd = eval.add_subcommand("needle-robot", "the needle robot's validation protocol in simulation: groups x (home + 3 known positions)");
  auto n = std::make_shared<NeedleRobotCommand>();
  cmd->add_option("--groups", n->groups, "set-ups of the robot on the table")->check(finite_range(1, 100))->capture_default_str();
  cmd->add_option("--size", n->size, "in-plane voxels, COLUMNSxROWS (0.39 mm each)")->capture_default_str();
  cmd->add_option("--slices", n->dimensions[2], "slices (1.25 mm each)")->check(finite_range(1, 2048))->capture_default_str();
  cmd->add_option("--bead-error-mm", n->bead_build_error_mm, "the holder as built: each bead off its model position (sd per axis)")
      ->check(finite_range(0, 5))->capture_default_str();
  cmd->add_option("--tolerance-mm", n->tolerance_mm, "how far a bead may lie from its matched model point (0: 0.5, or 4x the build error)")
      ->check(finite_range(0, 20))->capture_default_str();
  cmd->add_option("--seed", n->seed, "placements, noise and specks")->capture_default_str();
  add_common(*cmd, n->common);
  cmd->footer("Every scan has the needle, the steel carriage, specks and a stray bead. Example:\n  ignav eval needle-robot --json");
  cmd->callback([n, &exit_code] {
    auto size = parse_size(n->size);
    if (!size) {
      exit_code = report("eval needle-robot", size.error());
      return;
    }
    n->dimensions[0] = static_cast<std::size_t>(size->first);
    n->dimensions[1] = static_cast<std::size_t>(size->second);
    ProgressBar bar("scans", n->common);
    n->progress = [&bar](double f) { bar.update(f); };
    conclude("eval needle-robot", experiments::run_needle_robot_eval(*n), n->common, exit_code, [](const json& x) { fmt::print("{}", experiments::needle_robot_summary(x)); });
  });
}

struct XrayCaptureCommand : experiments::XrayCaptureOptions {
  Common common;
};

void add_xray_capture(CLI::App& eval, int& exit_code) {
  auto* cmd = eval.add_subcommand("xray-capture", "the 3D-2D registration's success rate against the initial offset, on the simulated C-arm");
  auto x = std::make_shared<XrayCaptureCommand>();
  cmd->add_option("--offsets-mm", x->offsets_mm, "initial offsets (each with offset x --deg-per-mm degrees)")->delimiter(',')->capture_default_str();
  cmd->add_option("--deg-per-mm", x->deg_per_mm, "the rotation per mm of offset")->check(finite_range(0, 10))->capture_default_str();
  cmd->add_option("--trials", x->trials, "registrations per offset")->check(CLI::Range(1, 10000))->capture_default_str();
  cmd->add_option("--success-mm", x->success_mm, "the mean target error below which a registration succeeds")->check(finite_range(0, 100, true))->capture_default_str();
  cmd->add_option("--seed", x->seed, "directions and noise")->capture_default_str();
  cmd->add_option("--plot", x->plot, "the success rate against the offset (PNG)");
  add_common(*cmd, x->common);
  cmd->callback([x, &exit_code] {
    ProgressBar bar("registrations", x->common);
    x->progress = [&bar](double f) { bar.update(f); };
    conclude("eval xray-capture", experiments::run_xray_capture_range(*x), x->common, exit_code,
             [](const json& r) { fmt::print("{}", experiments::xray_capture_summary(r)); });
  });
}

struct XrayRobotCommand : experiments::XrayRobotOptions {
  int guidance_size = 256;
  Common common;
};

void add_xray_robot(CLI::App& eval, int& exit_code) {
  auto* cmd = eval.add_subcommand("xray-robot", "the X-ray guided robot study in simulation: hand-eye by KC-Reg, 17 pedicle trajectories, vs optical tracking");
  auto x = std::make_shared<XrayRobotCommand>();
  cmd->add_option("--trajectories", x->trajectories, "labels such as 'L3 left' (default: all 17)")->delimiter(',');
  cmd->add_option("--calibration-poses", x->calibration_poses, "hand-eye stations")->check(CLI::Range(4, 1000))->capture_default_str();
  cmd->add_option("--calibration-views", x->calibration_views, "radial views per station")->check(CLI::Range(2, 64))->capture_default_str();
  cmd->add_option("--ct-spacing-mm", x->ct_spacing_mm, "the phantom CT's voxels")->check(finite_range(0.5, 5))->capture_default_str();
  cmd->add_option("--guidance-size", x->guidance_size, "the guidance views' pixels per side (the field of view kept: 307 mm)")->check(CLI::Range(32, 2048))->capture_default_str();
  cmd->add_option("--seed", x->seed, "the room, the noise, the starts")->capture_default_str();
  cmd->add_option("--tip-plot", x->tip_plot, "TRE_x per vertebra (PNG)");
  cmd->add_option("--axis-plot", x->axis_plot, "TRE_phi per vertebra (PNG)");
  add_common(*cmd, x->common);
  cmd->callback([x, &exit_code] {
    x->guidance_geometry.size_px = {x->guidance_size, x->guidance_size};
    x->guidance_geometry.pixel_mm = Eigen::Vector2d::Constant(307.2 / x->guidance_size);
    ProgressBar bar("xray-robot", x->common);
    x->progress = [&bar](double f, const std::string&) { bar.update(f); };
    conclude("eval xray-robot", experiments::run_xray_robot_eval(*x), x->common, exit_code,
             [](const json& r) { fmt::print("{}", experiments::xray_robot_summary(r)); });
  });
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  auto* eval = app.add_subcommand("eval", "evaluation protocols: tracking accuracy (the teaching paper's Table I), rate, TRE maps, registration Monte Carlo, the needle robot, X-ray capture range and the X-ray guided robot");
  eval->require_subcommand(1);
  add_accuracy(*eval, exit_code);
  add_tre_map(*eval, exit_code);
  add_mc(*eval, exit_code);
  add_rate(*eval, exit_code);
  add_needle_robot(*eval, exit_code);
  add_xray_capture(*eval, exit_code);
  add_xray_robot(*eval, exit_code);
}

}  // namespace ignav::cli
