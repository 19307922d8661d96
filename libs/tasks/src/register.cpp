// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/register.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/registration/coverage.hpp"
#include "ignav/registration/go_icp.hpp"
#include "ignav/registration/icp.hpp"
#include "ignav/registration/paired_point.hpp"

namespace ignav::tasks {

using nlohmann::json;
using io::to_json_row_major;

Result<json> register_points(const RegisterPointsOptions& c) {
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
    registration::HoldOptions hold = c.dwell;
    hold.hold = std::chrono::duration<double>(c.dwell_s);
    auto found = registration::find_dwells(tips, loaded->timestamps_s, hold);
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
                              moving.size(), c.dwell.radius_mm, c.dwell_s, c.recording.string(), fixed->size()));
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


namespace {

/// Traced points: x y z text (an optional count line), markups, or the points of a PLY/VTK/STL/OBJ.
Result<std::vector<Eigen::Vector3d>> read_traced(const std::filesystem::path& path) {
  if (io::is_point_set_file(path)) return io::read_points(path);
  auto mesh = io::read_mesh(path);
  if (!mesh) return std::unexpected(mesh.error());
  return mesh->points;
}

}  // namespace

Result<json> register_surface(const RegisterSurfaceOptions& c) {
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
    go.progress = [&c](double settled) {
      if (c.progress) c.progress(settled);
      return true;
    };
    auto r = registration::go_icp(*model, *field, *traced, go);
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

}  // namespace ignav::tasks
