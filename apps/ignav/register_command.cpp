// SPDX-License-Identifier: BSD-3-Clause
// ignav register points: paired-point registration with error analysis, from point files or from
// a pointer recording whose dwells are the digitized fiducials.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/registration/coverage.hpp"
#include "ignav/registration/dwell.hpp"
#include "ignav/registration/go_icp.hpp"
#include "ignav/registration/icp.hpp"
#include "ignav/registration/paired_point.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct PointsCommand {
  std::filesystem::path fixed;
  std::filesystem::path moving;
  std::filesystem::path recording;
  std::string transform;
  std::filesystem::path tip;
  std::filesystem::path targets;
  double fle_mm = 0;  // 0: use the estimate from FRE
  registration::DwellOptions dwell;
  std::filesystem::path out;
  Common common;
};


Result<json> run_points(const PointsCommand& c) {
  auto fixed = io::read_points(c.fixed);
  if (!fixed) return std::unexpected(fixed.error());
  std::vector<Eigen::Vector3d> moving;
  json dwells = json::array();
  if (!c.moving.empty() && !c.recording.empty()) {
    return fail(Errc::invalid_argument, "give --moving or --moving-recording, not both");
  }
  if (!c.moving.empty()) {
    auto m = io::read_points(c.moving);
    if (!m) return std::unexpected(m.error());
    moving = std::move(*m);
  } else if (!c.recording.empty()) {
    if (c.tip.empty()) return fail(Errc::invalid_argument, "--moving-recording needs --tip (the pointer's tip, from ignav calibrate pivot)");
    auto tip = io::read_tip(c.tip);
    if (!tip) return std::unexpected(tip.error());
    auto loaded = io::load_poses(c.recording, c.transform, "--transform");
    if (!loaded) return std::unexpected(loaded.error());
    std::vector<Eigen::Vector3d> tips;
    for (const auto& T : loaded->poses) tips.push_back(T * *tip);
    auto found = registration::find_dwells(tips, loaded->timestamps_s, c.dwell);
    if (!found) return std::unexpected(found.error());
    for (const auto& d : *found) {
      moving.push_back(d.mean_mm);
      dwells.push_back({{"mean_mm", {d.mean_mm.x(), d.mean_mm.y(), d.mean_mm.z()}}, {"start_s", d.start_s}, {"end_s", d.end_s},
                        {"samples", d.samples}, {"rms_spread_mm", d.rms_spread_mm}});
    }
    if (moving.size() != fixed->size()) {
      return fail(Errc::invalid_argument,
                  fmt::format("{} dwells (tip still within {} mm for {} s) in {} but {} fixed fiducials; they pair in order, so "
                              "hold the tip still once on each planned fiducial, in the plan's order",
                              moving.size(), c.dwell.radius_mm, c.dwell.min_duration_s, c.recording.string(), fixed->size()));
    }
  } else {
    return fail(Errc::invalid_argument, "give --moving POINTS, or --moving-recording REC with --transform and --tip");
  }
  auto r = registration::register_paired_points(*fixed, moving);
  if (!r) return std::unexpected(r.error());
  std::vector<Eigen::Vector3d> targets;
  if (!c.targets.empty()) {
    auto t = io::read_points(c.targets);
    if (!t) return std::unexpected(t.error());
    targets = std::move(*t);
  }
  if (c.fle_mm < 0 || !std::isfinite(c.fle_mm)) return fail(Errc::invalid_argument, fmt::format("--fle-mm {} must be >= 0", c.fle_mm));
  const double fle = c.fle_mm > 0 ? c.fle_mm : r->fle_estimate_mm;
  std::vector<double> predicted;
  if (!targets.empty()) {
    auto p = registration::predict_tre_mm(*fixed, targets, fle);
    if (!p) return std::unexpected(p.error());
    predicted = std::move(*p);
  }
  std::vector<std::string> warnings = r->warnings;
  if (!targets.empty() && c.fle_mm == 0 && fixed->size() == 3) {
    warnings.push_back("with 3 fiducials there is no FLE estimate: give --fle-mm to predict TRE");
  }
  warnings.push_back("a small FRE does not mean a small TRE: FRE and TRE are uncorrelated; judge by the predicted TRE at the "
                     "targets and by touching a known point");
  if (!c.out.empty()) {
    const auto ext = c.out.extension();
    if (ext == ".tfm") {
      if (auto ok = io::write_itk_transform(c.out, r->T_fixed_moving.matrix()); !ok) return std::unexpected(ok.error());
    } else if (ext == ".json") {
      if (auto ok = io::write_transforms_json(c.out, {io::NamedMatrix{"MovingToFixed", r->T_fixed_moving.matrix()}}); !ok) {
        return std::unexpected(ok.error());
      }
    } else if (auto ok = io::write_matrices(c.out, {r->T_fixed_moving.matrix()}); !ok) {
      return std::unexpected(ok.error());
    }
  }
  const auto nan_to_null = [](const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(std::isfinite(x) ? json(x) : json(nullptr));
    return a;
  };
  return json{{"T_fixed_moving", to_json_row_major(r->T_fixed_moving.matrix())},
              {"fre_mm", r->fre_mm},
              {"residuals_mm", r->residuals_mm},
              {"leave_one_out_mm", nan_to_null(r->leave_one_out_mm)},
              {"fle_estimate_mm", r->fle_estimate_mm},
              {"fle_used_mm", fle},
              {"predicted_tre_mm", predicted},
              {"fiducials", fixed->size()},
              {"dwells", dwells},
              {"warnings", warnings}};
}

// ------------------------------------------------------------------------------------------------
// register surface
// ------------------------------------------------------------------------------------------------

struct SurfaceCommand {
  std::filesystem::path model;
  std::filesystem::path points;
  std::string method = "icp";
  std::string metric = "plane";
  std::filesystem::path initial;
  double downsample_mm = 2.0;
  double trim = 1.0;
  double max_distance_mm = 1e9;
  int iterations = 100;
  double min_coverage = 0.28;
  double time_limit_s = 30;
  std::filesystem::path out;
  Common common;
};

/// Traced points: x y z text (an optional count line), markups, or the points of a PLY/VTK/STL/OBJ.
Result<std::vector<Eigen::Vector3d>> read_traced(const std::filesystem::path& path) {
  if (io::is_point_set_file(path)) return io::read_points(path);
  auto mesh = io::read_mesh(path);
  if (!mesh) return std::unexpected(mesh.error());
  return mesh->points;
}

Result<json> run_surface(const SurfaceCommand& c) {
  if (c.method != "icp" && c.method != "goicp") {
    return fail(Errc::invalid_argument, fmt::format("--method '{}' must be icp (from --initial) or goicp (global, no initial pose)", c.method));
  }
  if (!(c.min_coverage >= 0 && c.min_coverage <= 1)) {
    return fail(Errc::invalid_argument, fmt::format("--min-coverage {} must be a fraction 0..1", c.min_coverage));
  }
  const auto command_start = std::chrono::steady_clock::now();  // --time-limit-s counts from here
  auto mesh = io::read_mesh_or_points(c.model);
  if (!mesh) return std::unexpected(mesh.error());
  auto traced = read_traced(c.points);
  if (!traced) return std::unexpected(traced.error());
  const std::size_t read = traced->size();
  if (c.downsample_mm > 0) {
    auto thinned = registration::downsample(*traced, c.downsample_mm);
    if (!thinned) return std::unexpected(thinned.error());
    traced = std::move(*thinned);
  }
  registration::IcpOptions options;
  if (c.metric == "plane") {
    options.metric = registration::IcpMetric::point_to_plane;
  } else if (c.metric == "point") {
    options.metric = registration::IcpMetric::point_to_point;
  } else {
    return fail(Errc::invalid_argument, fmt::format("--metric '{}' must be plane or point", c.metric));
  }
  options.trim_fraction = c.trim;
  options.max_distance_mm = c.max_distance_mm;
  options.max_iterations = c.iterations;
  if (!c.initial.empty()) {
    if (c.method == "goicp") return fail(Errc::invalid_argument, "--initial is for --method icp; Go-ICP needs no starting pose");
    auto initial = io::read_rigid_file(c.initial, "--initial");
    if (!initial) return std::unexpected(initial.error());
    options.initial = *initial;
  }
  const auto start = std::chrono::steady_clock::now();
  auto model = registration::SurfaceModel::from_mesh(*mesh, 0.5);
  if (!model) return fail(model.error(), c.model.string() + ": ");
  const bool cloud = model->kind() == registration::ModelKind::point_cloud;
  // Enough of the organ traced? The reconstructed area of the tracing against the model's (for a
  // point cloud, the area of the surface reconstructed from its points the same way).
  double model_area_mm2 = model->surface_area_mm2();
  if (cloud) {
    auto area = registration::estimate_cloud_area_mm2(mesh->points);
    if (!area && c.min_coverage > 0) {
      return fail(area.error(), "the model is a point cloud whose surface area could not be reconstructed for the coverage gate "
                                "(--min-coverage 0 skips the gate): ");
    }
    model_area_mm2 = area ? *area : 0.0;
  }
  std::optional<registration::Coverage> coverage;
  if (model_area_mm2 > 0) {
    auto measured = registration::tracing_coverage(*traced, model_area_mm2);
    if (!measured) return std::unexpected(measured.error());
    coverage = *measured;
  }
  if (c.min_coverage > 0 && coverage && coverage->fraction < c.min_coverage) {
    return fail(Errc::ill_conditioned, fmt::format("the tracing covers {:.0f} % of the model's surface ({:.0f} of {:.0f} mm^2{}), below the "
                                                   "{:.0f} % needed (--min-coverage): trace a larger part of the organ, or lower the gate "
                                                   "knowingly",
                                                   100 * coverage->fraction, coverage->traced_area_mm2, model_area_mm2,
                                                   cloud ? ", reconstructed from the model's points" : "", 100 * c.min_coverage));
  }
  json result;
  Rigid3 T = Rigid3::Identity();
  if (c.method == "icp") {
    auto r = registration::icp(*model, *traced, options);
    if (!r) return std::unexpected(r.error());
    T = r->T_model_points;
    result = json{{"rms_mm", r->rms_mm}, {"inlier_fraction", r->inlier_fraction}, {"iterations", r->iterations}, {"converged", r->converged},
                  {"metric_used", r->metric == registration::IcpMetric::point_to_plane ? "plane" : "point"}};
  } else {
    auto field = registration::DistanceField::build(*model);
    if (!field) return std::unexpected(field.error());
    registration::GoIcpOptions go;
    go.outlier_fraction = std::clamp(1.0 - c.trim, 0.0, 0.5);
    // The limit is the command's: reading the model, the coverage check and the distance field
    // come out of it, and the search gets what is left (at least its ICP starts, ~0.1 s).
    const double spent_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - command_start).count();
    go.time_limit_s = std::max(0.01, c.time_limit_s - spent_s);
    const bool show = !c.common.json && !c.common.quiet;
    go.progress = [show](double settled) {
      if (show) std::fprintf(stderr, "\rGo-ICP: %3.0f %% of rotations settled", 100 * settled);
      return true;
    };
    auto r = registration::go_icp(*model, *field, *traced, go);
    if (show) std::fprintf(stderr, "\n");
    if (!r) return std::unexpected(r.error());
    T = r->T_model_points;
    result = json{{"rms_mm", r->rms_mm},
                  {"inlier_fraction", r->inlier_fraction},
                  {"iterations", r->rotation_cubes},
                  {"converged", r->optimal},
                  {"go_icp", {{"optimal", r->optimal},
                              {"upper_bound_mm2", r->upper_bound_mm2},
                              {"lower_bound_mm2", r->lower_bound_mm2},
                              {"tolerance_mm2", r->tolerance_mm2},
                              {"unresolved_cubes", r->unresolved_cubes},
                              {"unresolved_within_mm", r->unresolved_within_mm},
                              {"rotation_cubes", r->rotation_cubes},
                              {"translation_cubes", r->translation_cubes},
                              {"icp_runs", r->icp_runs},
                              {"seconds_to_best", r->seconds_to_best},
                              {"search_seconds", r->seconds},
                              {"prepare_seconds", spent_s},
                              {"stopped_at_time_limit", !r->optimal},
                              {"time_limit_s", c.time_limit_s},
                              {"field_cell_mm", field->cell_mm()}}}};
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!c.out.empty()) {
    if (auto ok = io::write_matrices(c.out, {T.matrix()}); !ok) return std::unexpected(ok.error());
  }
  result["T_model_points"] = to_json_row_major(T.matrix());
  result["coverage"] = coverage ? json(coverage->fraction) : json(nullptr);
  result["coverage_detail"] = {{"traced_area_mm2", coverage ? json(coverage->traced_area_mm2) : json(nullptr)},
                               {"model_area_mm2", model_area_mm2},
                               {"min_coverage", c.min_coverage},
                               {"spacing_mm", coverage ? json(coverage->spacing_mm) : json(nullptr)}};
  // Which model the distances (Go-ICP's bound, ICP's pairs) were measured to.
  result["model"] = {{"kind", cloud ? "point_cloud" : "mesh"},
                     {"triangles", mesh->triangles.size()},
                     {"points", mesh->points.size()},
                     {"samples", model->size()},
                     {"normals", model->has_normals()},
                     {"area_mm2", model_area_mm2},
                     {"area_from", cloud ? "the surface reconstructed from the points" : "the mesh"},
                     {"distances_to", cloud ? (model->has_normals() ? "the points, each a small disk along its normal" : "the points themselves")
                                            : "the mesh surface, sampled every 0.5 mm with the faces' normals"}};
  result["seconds"] = seconds;
  result["points_read"] = read;
  result["points_used"] = traced->size();
  result["method"] = c.method;
  result["metric"] = c.metric;
  result["model_area_mm2"] = model_area_mm2;
  return result;
}

}  // namespace

void add_register_command(CLI::App& app, int& exit_code) {
  auto* reg = app.add_subcommand("register", "register patient images to the tracker: paired points, surfaces");
  reg->require_subcommand(1);
  auto* points = reg->add_subcommand("points", "paired-point registration with FRE, leave-one-out, FLE estimate and predicted TRE");
  auto c = std::make_shared<PointsCommand>();
  points->add_option("--fixed", c->fixed, "fiducials in image space: .mrk.json, .fcsv or x y z text")->required();
  points->add_option("--moving", c->moving, "the same fiducials, digitized (same order)");
  points->add_option("--moving-recording", c->recording, "a pointer recording (PLUS); its dwells are the digitized fiducials");
  points->add_option("--transform", c->transform, "with a recording: the pointer's pose, e.g. StylusToReference");
  points->add_option("--tip", c->tip, "with a recording: StylusTipToStylus 4x4 file, or the JSON of ignav calibrate pivot");
  points->add_option("--targets", c->targets, "targets in image space: predicted TRE at each");
  points->add_option("--fle-mm", c->fle_mm, "RMS fiducial localisation error for the prediction (default: estimated from FRE)")->check(finite_range(0, 100));
  points->add_option("--dwell-radius-mm", c->dwell.radius_mm, "a dwell: the tip within this radius")->check(finite_range(0, 100, true))->capture_default_str();
  points->add_option("--dwell-s", c->dwell.min_duration_s, "... for at least this long")->check(finite_range(0, 3600, true))->capture_default_str();
  points->add_option("-o,--output", c->out, "write T_fixed_moving: 4x4 text, .json (MovingToFixed) or ITK .tfm");
  add_common(*points, c->common);
  points->footer("Examples:\n  ignav register points --fixed plan.mrk.json --moving touched.fcsv --targets targets.mrk.json\n"
                 "  ignav register points --fixed plan.mrk.json --moving-recording session.igs.mha --transform StylusToReference "
                 "--tip tip.json");
  points->callback([c, &exit_code] {
    conclude("register points", run_points(*c), c->common, exit_code, [&](const json& r) {
      fmt::print("FRE {:.3f} mm over {} fiducials; FLE estimate {:.3f} mm\n", r["fre_mm"].get<double>(), r["fiducials"].get<int>(),
                 r["fle_estimate_mm"].get<double>());
      const auto& res = r["residuals_mm"];
      const auto& loo = r["leave_one_out_mm"];
      for (std::size_t i = 0; i < res.size(); ++i) {
        fmt::print("  fiducial {:2}: residual {:.3f} mm{}\n", i + 1, res[i].get<double>(),
                   i < loo.size() && !loo[i].is_null() ? fmt::format(", left out {:.3f} mm", loo[i].get<double>()) : "");
      }
      const auto& tre = r["predicted_tre_mm"];
      for (std::size_t i = 0; i < tre.size(); ++i) {
        fmt::print("  target {:2}: predicted TRE {:.3f} mm (FLE {:.3f} mm)\n", i + 1, tre[i].get<double>(), r["fle_used_mm"].get<double>());
      }
      for (const auto& w : r["warnings"]) fmt::print("note: {}\n", w.get<std::string>());
      if (!c->out.empty()) fmt::print("wrote {}\n", c->out.string());
    });
  });

  auto* surface = reg->add_subcommand("surface", "register traced points to a model surface (ICP, Go-ICP), with a coverage gate");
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
    conclude("register surface", run_surface(*sc), sc->common, exit_code, [&](const json& r) {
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
      if (r.contains("metric_used") && r["metric_used"] != r["metric"])
        fmt::print("ICP ran point to point: the model has no normals for point to plane\n");
      fmt::print("RMS {:.3f} mm over {:.0f} % of {} points ({} of {} after thinning), {} iterations{}, {:.2f} s\n",
                 r["rms_mm"].get<double>(), 100 * r["inlier_fraction"].get<double>(), r["points_used"].get<std::size_t>(),
                 r["points_used"].get<std::size_t>(), r["points_read"].get<std::size_t>(), r["iterations"].get<int>(),
                 r["converged"].get<bool>() ? "" : " (not converged)", r["seconds"].get<double>());
      if (r.contains("go_icp") && r["go_icp"]["stopped_at_time_limit"].get<bool>())
        fmt::print("Go-ICP stopped at the time limit ({:g} s, of which {:.2f} s went to reading and preparing the model): the pose is the "
                   "best found, not proved optimal (raise --time-limit-s for a proof)\n",
                   r["go_icp"]["time_limit_s"].get<double>(), r["go_icp"]["prepare_seconds"].get<double>());
      if (!sc->out.empty()) fmt::print("wrote {}\n", sc->out.string());
    });
  });
}

}  // namespace ignav::cli
