// SPDX-License-Identifier: BSD-3-Clause
// ignav eval: the seed's evaluation protocols, runnable by anyone.
//   tracking-accuracy  the teaching paper's 27-location TRE experiment (paper's method vs ignav's)
//   tracking-rate      N transforms of a moving tool, timestamped in memory, written at the end
//   tre-map            per-vertex TRE of a registration, as a heat map
//   registration-mc    the touch-based study's cross-validation of paired-point registration
//   needle-robot       the needle-placement study's validation: 3 groups x home + 3 known positions
#include <unistd.h>

#include <iostream>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/experiments/evaluations.hpp"
#include "ignav/experiments/needle_robot_eval.hpp"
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

void print_accuracy(const json& r) {
  const auto cell = [](const json& v) { return v.is_null() ? std::string("   --") : fmt::format("{:5.2f}", v.get<double>()); };
  fmt::print("TRE (mm) over {} points in [0,100]^3 mm: paper's method | ignav ({} frames per location, camera {})\n\n",
             r["targets"].get<int>(), r["frames_per_location"].get<int>(), r["camera"].get<std::string>());
  fmt::print("{:10}{:^18}{:^18}{:^18}\n", "", "a", "b", "c");
  const auto& rows = r["locations"];
  for (int row = 0; row < 3; ++row) {
    for (int h = 0; h < 3; ++h) {
      std::string line = h == 0 ? fmt::format("r{} ", row + 1) : "   ";
      line += fmt::format("{:>4g} mm ", rows[static_cast<std::size_t>(row * 9 + h)]["height_mm"].get<double>());
      for (int col = 0; col < 3; ++col) {
        const auto& x = rows[static_cast<std::size_t>(row * 9 + col * 3 + h)];
        line += fmt::format("  {} | {}    ", cell(x["tre_paper_mm"]), cell(x["tre_ignav_mm"]));
      }
      fmt::print("{}\n", line);
    }
  }
  const auto stats = [](const json& s) {
    return fmt::format("median {:.2f} mm, p95 {:.2f} mm, max {:.2f} mm ({} of 27 locations)", s["median_mm"].get<double>(),
                       s["p95_mm"].get<double>(), s["max_mm"].get<double>(), s["locations_measured"].get<int>());
  };
  fmt::print("\npaper's method (one marker each, one frame, no refinement): {}\n", stats(r["paper"]));
  fmt::print("ignav (two-marker plates, edge-refined corners, {} frames averaged): {}\n", r["frames_per_location"].get<int>(),
             stats(r["ignav"]));
  fmt::print("ignav's median is {:.1f}x lower; target (median < 2 mm, >= 5x lower): {}\n", r["ratio_median"].get<double>(),
             r["target_met"].get<bool>() ? "met" : "NOT met");
  for (const auto& x : rows) {
    if (!x["note"].get<std::string>().empty()) fmt::print("  {}: {}\n", x["location"].get<std::string>(), x["note"].get<std::string>());
  }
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
    conclude("eval tracking-accuracy", experiments::run_tracking_accuracy(*a), a->common, exit_code, print_accuracy);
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
    conclude("eval tre-map", experiments::run_tre_map(*m), m->common, exit_code, [&](const json& r) {
      fmt::print("TRE over {} vertices: RMS {:.3f} mm, max {:.3f} mm; wrote {} (scalar TRE_mm)\n", r["vertices"].get<std::size_t>(),
                 r["rms_mm"].get<double>(), r["max_mm"].get<double>(), r["output"].get<std::string>());
    });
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
    conclude("eval registration-mc", experiments::run_registration_mc(*q), q->common, exit_code, [&](const json& x) {
      fmt::print("{} candidates, {} repetitions per N, FLE {:.2f} mm ({:.1f} s)\n", x["candidates"].get<std::size_t>(),
                 x["repetitions"].get<std::size_t>(), x["fle_mm"].get<double>(), x["seconds"].get<double>());
      fmt::print("   N    FRE   FLE est   TRE rms   TRE p95   TRE pred   corr(FRE,TRE)\n");
      for (const auto& row : x["rows"]) {
        fmt::print("  {:2}  {:5.3f}    {:5.3f}     {:5.3f}     {:5.3f}      {:5.3f}        {:+.2f}\n", row["points"].get<std::size_t>(),
                   row["fre_rms_mm"].get<double>(), row["fle_estimate_rms_mm"].get<double>(), row["tre_rms_mm"].get<double>(),
                   row["tre_p95_mm"].get<double>(), row["predicted_tre_rms_mm"].get<double>(), row["fre_tre_correlation"].get<double>());
      }
      fmt::print("FRE and TRE are uncorrelated: a small FRE does not mean a small TRE.\n");
      if (!x["plot"].get<std::string>().empty()) fmt::print("wrote {}\n", x["plot"].get<std::string>());
      if (!x["csv"].get<std::string>().empty()) fmt::print("wrote {}\n", x["csv"].get<std::string>());
    });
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
    conclude("eval tracking-rate", experiments::run_tracking_rate(*r), r->common, exit_code, [&](const json& x) {
      fmt::print("{} frames in {:.2f} s: {:.1f} Hz; latency median {:.2f} ms, p95 {:.2f} ms, max {:.2f} ms; tools ok in {:.1f} % of frames{}\n",
                 x["frames"].get<std::size_t>(), x["seconds"].get<double>(), x["rate_hz"].get<double>(),
                 x["latency_ms"]["median"].get<double>(), x["latency_ms"]["p95"].get<double>(),
                 x["latency_ms"]["max"].get<double>(), 100 * x["ok_fraction"].get<double>(),
                 x["ended"].get<std::string>().empty() ? "" : "; " + x["ended"].get<std::string>());
      if (r->filter) fmt::print("one-euro filter on: it adds {:.0f} ms of lag at 100 mm/s\n", x["filter_lag_ms_at_100_mm_s"].get<double>());
      if (!r->out.empty()) fmt::print("wrote {}\n", r->out.string());
    });
  });
}

struct NeedleRobotCommand : experiments::NeedleRobotEvalOptions {
  std::string size = "512x512";
  Common common;
};

void print_needle_robot(const json& r) {
  fmt::print("group position  joints (mm)                   matched/candidates correct  RMS mm  tip mm | motion: commanded  tip err mm  angle err deg\n");
  for (const auto& s : r["scans"]) {
    const auto& q = s["joints_mm"];
    const std::string where = fmt::format("{:3}   {:5}   ({:6.2f} {:6.2f} {:6.2f} {:6.2f})", s["group"].get<int>(), s["position"].get<std::string>(),
                                          q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    if (s.contains("error")) {
      fmt::print("{}  not registered: {}\n", where, s["error"].get<std::string>());
      continue;
    }
    std::string motion;
    if (s.contains("motion"))
      motion = fmt::format("{:6.2f} mm {:4.1f} deg   {:7.3f}     {:7.3f}", s["motion"]["commanded_mm"].get<double>(), s["motion"]["commanded_deg"].get<double>(),
                           s["motion"]["tip_error_mm"].get<double>(), s["motion"]["angle_error_deg"].get<double>());
    fmt::print("{}   {:2}/{:<2}      {:2}     {:6.3f}  {:6.3f} | {}\n", where, s["matched"].get<int>(), s["candidates"].get<int>(), s["correct"].get<int>(),
               s["rms_mm"].get<double>(), s["tip_error_mm"].get<double>(), motion);
  }
  const auto& m = r["summary"];
  fmt::print("{} of {} scans registered, {} with every bead found, {} with every bead labelled right (the study's principal-axis sort: {}); RMS {:.3f} +- {:.3f} mm (max {:.3f}); tip "
             "error max {:.3f} mm; motion tip error max {:.3f} mm; detection {:.3f} s per scan (study: 12 of 12, {} mm, {} s)\n",
             m["detected"].get<int>(), m["scans"].get<int>(), m["all_found"].get<int>(), m["all_correct"].get<int>(),
             m["baseline_all_correct"].get<int>(), m["rms_mm"]["mean"].get<double>(),
             m["rms_mm"]["sd"].get<double>(), m["rms_mm"]["max"].get<double>(), m["tip_error_mm"]["max"].get<double>(),
             m["motion_tip_error_mm"]["max"].get<double>(), m["detect_seconds"]["mean"].get<double>(), r["study"]["rms_mm"].get<std::string>(),
             r["study"]["seconds_per_scan"].get<int>());
}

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
    conclude("eval needle-robot", experiments::run_needle_robot_eval(*n), n->common, exit_code, print_needle_robot);
  });
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  auto* eval = app.add_subcommand("eval", "evaluation protocols: tracking accuracy (the teaching paper's Table I), rate, TRE maps, registration Monte Carlo, the needle robot");
  eval->require_subcommand(1);
  add_accuracy(*eval, exit_code);
  add_tre_map(*eval, exit_code);
  add_mc(*eval, exit_code);
  add_rate(*eval, exit_code);
  add_needle_robot(*eval, exit_code);
}

}  // namespace ignav::cli
