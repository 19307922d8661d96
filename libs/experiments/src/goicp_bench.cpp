// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/experiments/goicp_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <tbb/global_control.h>

#include "ignav/core/rigid.hpp"
#include "ignav/core/statistics.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/registration/icp.hpp"

namespace ignav::experiments {
namespace {

using nlohmann::json;



/// The search as the options ask for it, on at most `points` search points.
registration::GoIcpOptions search_options(const GoIcpBench& c, std::size_t points) {
  registration::GoIcpOptions o;
  o.time_limit_s = c.time_limit_s;
  o.tolerance_mm2 = c.tolerance_mm2;
  o.outlier_fraction = c.outlier_fraction;
  o.basin_mm = c.basin_mm;
  o.search_points = std::min(c.search_points, points);
  return o;
}

/// --data: the data cloud as given (as Go-ICP's demo registers data_bunny.txt to model_bunny.txt),
/// spread down to --points by farthest-point sampling, registered --trials times (for the time;
/// the answer is the same each time) with no initial pose.
Result<json> run_goicp_on_data(const GoIcpBench& c, const Mesh& mesh, const Mesh& data, const std::optional<Rigid3>& truth,
                               const registration::SurfaceModel& model, const registration::DistanceField& field, double field_s) {
  const auto points = registration::farthest_point_sample(data.points, c.points);
  std::vector<double> seconds;
  json trials = json::array();
  registration::GoIcpResult last;
  for (int k = 0; k < c.trials; ++k) {
    auto go = registration::go_icp(model, field, points, search_options(c, points.size()));
    if (!go) return std::unexpected(go.error());
    seconds.push_back(go->seconds);
    last = *go;
    trials.push_back({{"goicp_s", go->seconds}, {"goicp_optimal", go->optimal}, {"rms_mm", go->rms_mm}});
  }
  json out{{"model_points", model.size()},
           {"model_kind", model.kind() == registration::ModelKind::point_cloud ? "point_cloud" : "mesh"},
           {"data", c.data.string()},
           {"data_points_read", data.points.size()},
           {"points", points.size()},
           {"trials", c.trials},
           {"threads", c.threads},
           {"field_build_s", field_s},
           {"tolerance_mm2", last.tolerance_mm2},
           {"optimal", last.optimal},
           {"rms_mm", last.rms_mm},
           {"median_s", percentile(seconds, 0.5)},
           {"max_s", percentile(seconds, 1.0)},
           {"T_model_data", io::to_json_row_major(last.T_model_points.matrix())},
           {"per_trial", trials}};
  if (truth) {
    double sq = 0;  // over the model's points: where the answer puts each, against the truth
    for (const auto& p : mesh.points) sq += (last.T_model_points * (truth->inverse() * p) - p).squaredNorm();
    out["error_rms"] = std::sqrt(sq / static_cast<double>(mesh.points.size()));
    out["rotation_error_rad"] = rotation_angle_rad(last.T_model_points, *truth);
  }
  return out;
}

/// The model: a point cloud as it is, a mesh sampled to about c.model_points points.
Result<registration::SurfaceModel> sampled_model(const GoIcpBench& c, const Mesh& mesh) {
  // A mesh is sampled to about the asked number of points; a point cloud is taken as it is.
  auto model = registration::SurfaceModel::from_mesh(mesh, 1.0);
  if (!model) return fail(model.error(), c.model.string() + ": ");
  if (model->kind() == registration::ModelKind::mesh) {
    double area = 0;
    for (const auto& t : mesh.triangles) area += 0.5 * (mesh.points[t[1]] - mesh.points[t[0]]).cross(mesh.points[t[2]] - mesh.points[t[0]]).norm();
    if (!(area > 0)) return fail(Errc::invalid_argument, fmt::format("{}: the mesh has no surface area", c.model.string()));
    double spacing = std::sqrt(area / static_cast<double>(c.model_points));
    for (int refine = 0; refine < 4; ++refine) {
      model = registration::SurfaceModel::from_mesh(mesh, spacing);
      if (!model) return std::unexpected(model.error());
      spacing *= std::sqrt(static_cast<double>(model->size()) / static_cast<double>(c.model_points));
    }
  }
  return model;
}

/// The traced region: the 55 % of the model below a plane across its second-longest extent,
/// thinned until about c.points remain.
std::vector<Eigen::Vector3d> traced_patch(const GoIcpBench& c, const Mesh& mesh) {
  Eigen::Vector3d lo = mesh.points[0], hi = mesh.points[0];
  for (const auto& p : mesh.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d extent = hi - lo;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (extent[a] < extent.maxCoeff() && (extent[axis] == extent.maxCoeff() || extent[a] > extent[axis])) axis = a;
  }
  std::vector<Eigen::Vector3d> side;
  for (const auto& p : mesh.points) {
    if (p[axis] < lo[axis] + 0.55 * extent[axis]) side.push_back(p);
  }
  std::vector<Eigen::Vector3d> patch;
  for (double s = 1.0; patch.empty() || patch.size() > c.points; s *= 1.03) patch = *registration::downsample(side, s);
  return patch;
}

/// Trials from random poses: Go-ICP against plain ICP from the identity, on the traced patch.
Result<json> run_goicp_trials(const GoIcpBench& c, const Mesh& mesh, const std::vector<Eigen::Vector3d>& patch,
                              const registration::SurfaceModel& model, const registration::DistanceField& field, double field_s) {
  std::mt19937 rng(c.seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-100, 100);
  std::vector<double> go_s, icp_s, found_s, unresolved_mm;
  int go_ok = 0, icp_ok = 0, optimal = 0;
  double tolerance_used = 0;
  json trials = json::array();
  for (int k = 0; k < c.trials; ++k) {
    // A uniformly random rotation (a normalised Gaussian quaternion) and a translation within 100 mm.
    Rigid3 T_points_model = Rigid3::Identity();
    T_points_model.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    T_points_model.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    std::vector<Eigen::Vector3d> traced;
    for (const auto& p : patch) traced.push_back(T_points_model * p + c.noise_mm * Eigen::Vector3d(g(rng), g(rng), g(rng)));
    const auto tre = [&](const Rigid3& T) {
      double sq = 0;
      for (const auto& p : mesh.points) sq += (T * (T_points_model * p) - p).squaredNorm();
      return std::sqrt(sq / static_cast<double>(mesh.points.size()));
    };
    auto go = registration::go_icp(model, field, traced, search_options(c, traced.size()));
    if (!go) return std::unexpected(go.error());
    const double go_tre = tre(go->T_model_points);
    go_s.push_back(go->seconds);
    tolerance_used = go->tolerance_mm2;
    found_s.push_back(go->seconds_to_best);
    go_ok += go_tre < c.success_mm ? 1 : 0;
    optimal += go->optimal ? 1 : 0;
    if (go->optimal) unresolved_mm.push_back(go->unresolved_within_mm);
    const auto icp_start = std::chrono::steady_clock::now();
    auto plain = registration::icp(model, traced);
    icp_s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - icp_start).count());
    const double icp_tre = plain ? tre(plain->T_model_points) : std::numeric_limits<double>::infinity();
    icp_ok += icp_tre < c.success_mm ? 1 : 0;
    trials.push_back({{"goicp_tre_mm", go_tre}, {"goicp_s", go->seconds}, {"goicp_found_s", go->seconds_to_best}, {"goicp_optimal", go->optimal},
                      {"goicp_unresolved_within_mm", go->unresolved_within_mm},
                      {"goicp_rotation_cubes", go->rotation_cubes}, {"goicp_translation_cubes", go->translation_cubes}, {"icp_tre_mm", plain ? json(icp_tre) : json(nullptr)}});
    if (c.on_trial) c.on_trial(k + 1, trials.back());
  }
  const double n = c.trials;
  return json{{"model_points", model.size()},
              {"model_kind", model.kind() == registration::ModelKind::point_cloud ? "point_cloud" : "mesh"},
              {"points", patch.size()},
              {"trials", c.trials},
              {"threads", c.threads},
              {"field_build_s", field_s},
              {"field_cell_mm", field.cell_mm()},
              {"tolerance_mm2", tolerance_used},
              {"outlier_fraction", c.outlier_fraction},
              {"basin_mm", c.basin_mm},
              {"search_points", c.search_points},
              {"goicp", {{"success_rate", go_ok / n}, {"optimal_rate", optimal / n}, {"median_s", percentile(go_s, 0.5)},
                         {"p95_s", percentile(go_s, 0.95)}, {"max_s", percentile(go_s, 1.0)},
                         {"found_median_s", percentile(found_s, 0.5)}, {"found_p95_s", percentile(found_s, 0.95)},
                         {"unresolved_within_mm_max", unresolved_mm.empty() ? json(nullptr) : json(percentile(unresolved_mm, 1.0))}}},
              {"icp_from_identity", {{"success_rate", icp_ok / n}, {"median_s", percentile(icp_s, 0.5)}}},
              {"success_tre_mm", c.success_mm},
              {"per_trial", trials}};
}

}  // namespace

Result<json> run_goicp_bench(const GoIcpBench& c) {
  if (c.trials < 1 || c.points < 10 || c.threads < 1) return fail(Errc::invalid_argument, "--trials >= 1, --points >= 10 and --threads >= 1");
  if (c.search_points < 6 || c.search_points > c.points) {
    return fail(Errc::invalid_argument, fmt::format("--search-points {}: must be from 6 (the bounds need that many) to --points ({})", c.search_points, c.points));
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(c.threads));
  auto mesh = io::read_mesh_or_points(c.model);
  if (!mesh) return std::unexpected(mesh.error());
  // --data and --true are read before the model's field is built, so that a bad file fails at once.
  Mesh data;
  std::optional<Rigid3> truth;
  if (!c.data.empty()) {
    auto read = io::read_mesh_or_points(c.data);
    if (!read) return std::unexpected(read.error());
    data = std::move(*read);
    if (!c.truth.empty()) {
      auto T = io::read_rigid_file(c.truth, "--true");
      if (!T) return std::unexpected(T.error());
      truth = *T;
    }
  }
  auto model = sampled_model(c, *mesh);
  if (!model) return std::unexpected(model.error());
  const auto field_start = std::chrono::steady_clock::now();
  auto field = registration::DistanceField::build(*model);
  if (!field) return std::unexpected(field.error());
  const double field_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - field_start).count();
  if (!c.data.empty()) return run_goicp_on_data(c, *mesh, data, truth, *model, *field, field_s);
  return run_goicp_trials(c, *mesh, traced_patch(c, *mesh), *model, *field, field_s);
}

}  // namespace ignav::experiments
