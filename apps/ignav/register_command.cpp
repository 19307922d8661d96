// SPDX-License-Identifier: BSD-3-Clause
// ignav register points: paired-point registration with error analysis, from point files or from
// a pointer recording whose dwells are the digitized fiducials.
#include <cstdio>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/register.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct PointsCommand : tasks::RegisterPointsOptions {
  Common common;
};

struct SurfaceCommand : tasks::RegisterSurfaceOptions {
  Common common;
};

void print_points(const json& r, const PointsCommand& c) {
  fmt::print("FRE {:.3f} mm over {} fiducials; FLE estimate {:.3f} mm\n", r["fre_mm"].get<double>(), r["fiducials"].get<int>(),
             r["fle_estimate_mm"].get<double>());
  const auto& res = r["residuals_mm"];
  const auto& loo = r["leave_one_out_mm"];
  for (std::size_t i = 0; i < res.size(); ++i) {
    fmt::print("  fiducial {:2}: residual {:.3f} mm{}\n", i + 1, res[i].get<double>(),
               i < loo.size() && !loo[i].is_null() ? fmt::format(", left out {:.3f} mm", loo[i].get<double>()) : "");
  }
  const auto& tre = r["predicted_tre_mm"];
  for (std::size_t i = 0; i < tre.size(); ++i)
    fmt::print("  target {:2}: predicted TRE {:.3f} mm (FLE {:.3f} mm)\n", i + 1, tre[i].get<double>(), r["fle_used_mm"].get<double>());
  for (const auto& w : r["warnings"]) fmt::print("note: {}\n", w.get<std::string>());
  if (!c.out.empty()) fmt::print("wrote {}\n", c.out.string());
}

void print_surface(const json& r, const SurfaceCommand& c) {
  const auto& m = r["model"];
  if (m["kind"] == "point_cloud") {
    fmt::print("model: a point cloud of {} points{}; distances (Go-ICP's bound, ICP's pairs) are to {}\n", m["points"].get<std::size_t>(),
               m["normals"].get<bool>() ? " with normals" : "", m["distances_to"].get<std::string>());
  } else {
    fmt::print("model: a mesh of {} triangles; distances are to {}\n", m["triangles"].get<std::size_t>(), m["distances_to"].get<std::string>());
  }
  if (r["coverage"].is_null()) {
    fmt::print("coverage not measured (the model's area is unknown)\n");
  } else {
    fmt::print("coverage {:.0f} % of the model's surface{}\n", 100 * r["coverage"].get<double>(),
               m["kind"] == "point_cloud" ? " (its area reconstructed from its points)" : "");
  }
  if (r.contains("metric_used") && r["metric_used"] != r["metric"]) fmt::print("ICP ran point to point: the model has no normals for point to plane\n");
  fmt::print("RMS {:.3f} mm over {:.0f} % of {} points ({} of {} after thinning), {} iterations{}, {:.2f} s\n", r["rms_mm"].get<double>(),
             100 * r["inlier_fraction"].get<double>(), r["points_used"].get<std::size_t>(), r["points_used"].get<std::size_t>(),
             r["points_read"].get<std::size_t>(), r["iterations"].get<int>(), r["converged"].get<bool>() ? "" : " (not converged)",
             r["seconds"].get<double>());
  if (r.contains("go_icp") && r["go_icp"]["stopped_at_time_limit"].get<bool>())
    fmt::print("Go-ICP stopped at the time limit ({:g} s, of which {:.2f} s went to reading and preparing the model): the pose is the "
               "best found, not proved optimal (raise --time-limit-s for a proof)\n",
               r["go_icp"]["time_limit_s"].get<double>(), r["go_icp"]["prepare_seconds"].get<double>());
  if (!c.out.empty()) fmt::print("wrote {}\n", c.out.string());
}

void add_points(CLI::App& reg, int& exit_code) {
  auto* points = reg.add_subcommand("points", "paired-point registration with FRE, leave-one-out, FLE estimate and predicted TRE");
  auto c = std::make_shared<PointsCommand>();
  points->add_option("--fixed", c->fixed, "fiducials in image space: .mrk.json, .fcsv or x y z text")->required();
  points->add_option("--moving", c->moving, "the same fiducials, digitized (same order)");
  points->add_option("--moving-recording", c->recording, "a pointer recording (PLUS); its dwells are the digitized fiducials");
  points->add_option("--transform", c->transform, "with a recording: the pointer's pose, e.g. StylusToReference");
  points->add_option("--tip", c->tip, "with a recording: StylusTipToStylus 4x4 file, or the JSON of ignav calibrate pivot");
  points->add_option("--targets", c->targets, "targets in image space: predicted TRE at each");
  points->add_option("--fle-mm", c->fle_mm, "RMS fiducial localisation error for the prediction (default: estimated from FRE)")->check(finite_range(0, 100));
  points->add_option("--dwell-radius-mm", c->dwell.radius_mm, "a dwell: the tip within this radius")->check(finite_range(0, 100, true))->capture_default_str();
  points->add_option("--dwell-s", c->dwell_s, "... for at least this long")->check(finite_range(0, 3600, true))->capture_default_str();
  points->add_option("-o,--output", c->out, "write T_fixed_moving: 4x4 text, .json (MovingToFixed) or ITK .tfm");
  add_common(*points, c->common);
  points->footer("Examples:\n  ignav register points --fixed plan.mrk.json --moving touched.fcsv --targets targets.mrk.json\n"
                 "  ignav register points --fixed plan.mrk.json --moving-recording session.igs.mha --transform StylusToReference "
                 "--tip tip.json");
  points->callback([c, &exit_code] {
    conclude("register points", tasks::register_points(*c), c->common, exit_code, [&](const json& r) { print_points(r, *c); });
  });
}

void add_surface(CLI::App& reg, int& exit_code) {
  auto* surface = reg.add_subcommand("surface", "register traced points to a model surface (ICP, Go-ICP), with a coverage gate");
  auto sc = std::make_shared<SurfaceCommand>();
  surface->add_option("--model", sc->model, "model: a mesh (STL, PLY, VTK, OBJ) or a point cloud (x y z text, markups, a PLY/VTK without faces)")
      ->required();
  surface->add_option("--points", sc->points, "traced points: x y z text (optional count line), markups, PLY or VTK")->required();
  surface->add_option("--method", sc->method, "icp (from --initial) | goicp (globally optimal, no initial pose)")->capture_default_str();
  surface->add_option("--min-coverage", sc->min_coverage, "refuse tracings that cover less of the model's area than this (0: no gate)")
      ->capture_default_str();
  surface->add_option("--time-limit-s", sc->time_limit_s, "goicp: stop the search after this long, with the best found")
      ->check(finite_range(0, 86400, true))
      ->capture_default_str();
  surface->add_option("--metric", sc->metric, "plane (point-to-plane) | point")->capture_default_str();
  surface->add_option("--initial", sc->initial, "starting T_model_points (4x4), e.g. from ignav register points");
  surface->add_option("--downsample-mm", sc->downsample_mm, "thin the points: none closer than this (0: keep all)")->check(finite_range(0, 1000))->capture_default_str();
  surface->add_option("--trim", sc->trim, "keep this fraction of the closest pairs (0.3..1)")->check(finite_range(0.3, 1))->capture_default_str();
  surface->add_option("--max-distance-mm", sc->max_distance_mm, "ignore pairs further apart")->check(finite_range(0, 1e6, true));
  surface->add_option("--iterations", sc->iterations, "at most")->check(finite_range(1, 1e6))->capture_default_str();
  surface->add_option("-o,--output", sc->out, "write T_model_points (4x4 text)");
  add_common(*surface, sc->common);
  surface->footer("Examples:\n  ignav register surface --model liver.vtk --points traced.txt --initial T_points.txt --trim 0.9 -o T.txt\n"
                  "  ignav register surface --model kidney.vtk --points traced.txt --method goicp --trim 0.9 --json");
  surface->callback([sc, &exit_code] {
    const bool show = !sc->common.json && !sc->common.quiet;
    if (show && sc->method == "goicp") sc->progress = [](double settled) { std::fprintf(stderr, "\rGo-ICP: %3.0f %% of rotations settled", 100 * settled); };
    auto result = tasks::register_surface(*sc);
    if (sc->progress) std::fprintf(stderr, "\n");
    conclude("register surface", result, sc->common, exit_code, [&](const json& r) { print_surface(r, *sc); });
  });
}

}  // namespace

void add_register_command(CLI::App& app, int& exit_code) {
  auto* reg = app.add_subcommand("register", "register patient images to the tracker (paired points, surfaces) or to radiographs (xray)");
  reg->require_subcommand(1);
  add_points(*reg, exit_code);
  add_surface(*reg, exit_code);
  add_xray_registration(*reg, exit_code);
}

}  // namespace ignav::cli
