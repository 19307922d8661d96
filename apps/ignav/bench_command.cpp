// SPDX-License-Identifier: BSD-3-Clause
// ignav bench: measurements too long for a Google Benchmark loop.
//   goicp   Go-ICP from random poses against plain ICP, on one core: success rates and times
//   igtl    OpenIGTLink latency, throughput and many clients, against the reference library
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include "bench_igtl.hpp"
#include "cli.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/registration/go_icp.hpp"
#include "ignav/registration/icp.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct GoIcpBench {
  std::filesystem::path model;
  std::filesystem::path data;  ///< a data cloud registered as it lies (Go-ICP's demo), instead of patches of the model
  std::filesystem::path truth; ///< with --data: T_model_data, for the error of the answer
  std::size_t model_points = 175000;
  std::size_t points = 300;
  int trials = 20;
  double noise_mm = 0.3;
  double success_mm = 2.0;
  double time_limit_s = 30;
  double tolerance_mm2 = registration::GoIcpOptions{}.tolerance_mm2;
  double outlier_fraction = registration::GoIcpOptions{}.outlier_fraction;
  double basin_mm = registration::GoIcpOptions{}.basin_mm;
  std::size_t search_points = registration::GoIcpOptions{}.search_points;
  int threads = 1;
  std::uint32_t seed = 1;
  Common common;
};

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
    registration::GoIcpOptions options;
    options.time_limit_s = c.time_limit_s;
    options.tolerance_mm2 = c.tolerance_mm2;
    options.outlier_fraction = c.outlier_fraction;
    options.basin_mm = c.basin_mm;
    options.search_points = std::min(c.search_points, points.size());
    auto go = registration::go_icp(model, field, points, options);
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
           {"T_model_data", to_json_row_major(last.T_model_points.matrix())},
           {"per_trial", trials}};
  if (truth) {
    double sq = 0;  // over the model's points: where the answer puts each, against the truth
    for (const auto& p : mesh.points) sq += (last.T_model_points * (truth->inverse() * p) - p).squaredNorm();
    out["error_rms"] = std::sqrt(sq / static_cast<double>(mesh.points.size()));
    out["rotation_error_rad"] = rotation_angle_rad(last.T_model_points, *truth);
  }
  return out;
}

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
  // A mesh is sampled to about the asked number of points; a point cloud is taken as it is.
  auto model = registration::SurfaceModel::from_mesh(*mesh, 1.0);
  if (!model) return fail(model.error(), c.model.string() + ": ");
  if (model->kind() == registration::ModelKind::mesh) {
    double area = 0;
    for (const auto& t : mesh->triangles) area += 0.5 * (mesh->points[t[1]] - mesh->points[t[0]]).cross(mesh->points[t[2]] - mesh->points[t[0]]).norm();
    if (!(area > 0)) return fail(Errc::invalid_argument, fmt::format("{}: the mesh has no surface area", c.model.string()));
    double spacing = std::sqrt(area / static_cast<double>(c.model_points));
    for (int refine = 0; refine < 4; ++refine) {
      model = registration::SurfaceModel::from_mesh(*mesh, spacing);
      if (!model) return std::unexpected(model.error());
      spacing *= std::sqrt(static_cast<double>(model->size()) / static_cast<double>(c.model_points));
    }
  }
  const auto field_start = std::chrono::steady_clock::now();
  auto field = registration::DistanceField::build(*model);
  if (!field) return std::unexpected(field.error());
  const double field_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - field_start).count();
  if (!c.data.empty()) return run_goicp_on_data(c, *mesh, data, truth, *model, *field, field_s);
  // The traced region: the 55 % of the model below a plane across its second-longest extent,
  // thinned until about `points` remain.
  Eigen::Vector3d lo = mesh->points[0], hi = mesh->points[0];
  for (const auto& p : mesh->points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d extent = hi - lo;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (extent[a] < extent.maxCoeff() && (extent[axis] == extent.maxCoeff() || extent[a] > extent[axis])) axis = a;
  }
  std::vector<Eigen::Vector3d> side;
  for (const auto& p : mesh->points) {
    if (p[axis] < lo[axis] + 0.55 * extent[axis]) side.push_back(p);
  }
  std::vector<Eigen::Vector3d> patch;
  for (double s = 1.0; patch.empty() || patch.size() > c.points; s *= 1.03) patch = *registration::downsample(side, s);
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
      for (const auto& p : mesh->points) sq += (T * (T_points_model * p) - p).squaredNorm();
      return std::sqrt(sq / static_cast<double>(mesh->points.size()));
    };
    registration::GoIcpOptions options;
    options.time_limit_s = c.time_limit_s;
    options.tolerance_mm2 = c.tolerance_mm2;
    options.outlier_fraction = c.outlier_fraction;
    options.basin_mm = c.basin_mm;
    options.search_points = c.search_points;
    auto go = registration::go_icp(*model, *field, traced, options);
    if (!go) return std::unexpected(go.error());
    const double go_tre = tre(go->T_model_points);
    go_s.push_back(go->seconds);
    tolerance_used = go->tolerance_mm2;
    found_s.push_back(go->seconds_to_best);
    go_ok += go_tre < c.success_mm ? 1 : 0;
    optimal += go->optimal ? 1 : 0;
    if (go->optimal) unresolved_mm.push_back(go->unresolved_within_mm);
    const auto icp_start = std::chrono::steady_clock::now();
    auto plain = registration::icp(*model, traced);
    icp_s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - icp_start).count());
    const double icp_tre = plain ? tre(plain->T_model_points) : std::numeric_limits<double>::infinity();
    icp_ok += icp_tre < c.success_mm ? 1 : 0;
    trials.push_back({{"goicp_tre_mm", go_tre}, {"goicp_s", go->seconds}, {"goicp_found_s", go->seconds_to_best}, {"goicp_optimal", go->optimal},
                      {"goicp_unresolved_within_mm", go->unresolved_within_mm},
                      {"goicp_rotation_cubes", go->rotation_cubes}, {"goicp_translation_cubes", go->translation_cubes}, {"icp_tre_mm", plain ? json(icp_tre) : json(nullptr)}});
    if (!c.common.json && !c.common.quiet) {
      fmt::print(stderr, "trial {:3}: Go-ICP {:6.2f} s (answer found at {:.2f} s), TRE {:8.3f} mm{}; ICP from identity TRE {}\n", k + 1,
                 go->seconds, go->seconds_to_best, go_tre,
                 go->optimal ? "" : " (time limit)", plain ? fmt::format("{:.1f} mm", icp_tre) : "failed");
    }
  }
  const double n = c.trials;
  return json{{"model_points", model->size()},
              {"model_kind", model->kind() == registration::ModelKind::point_cloud ? "point_cloud" : "mesh"},
              {"points", patch.size()},
              {"trials", c.trials},
              {"threads", c.threads},
              {"field_build_s", field_s},
              {"field_cell_mm", field->cell_mm()},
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

void add_bench_command(CLI::App& app, int& exit_code) {
  auto* bench = app.add_subcommand("bench", "measurements against a baseline that are too long for the benchmark binaries");
  bench->require_subcommand(1);
  auto* igtl = bench->add_subcommand("igtl", "OpenIGTLink on loopback: tracking frame to message latency, flood throughput, many clients");
  auto io = std::make_shared<IgtlBenchOptions>();
  auto icommon = std::make_shared<Common>();
  igtl->add_option("--messages", io->messages, "latency: messages at --rate-hz")->check(finite_range(1, 1e9))->capture_default_str();
  igtl->add_option("--rate-hz", io->rate_hz, "latency: send rate")->check(finite_range(0, 1e6, true))->capture_default_str();
  igtl->add_option("--flood", io->flood, "throughput: messages sent as fast as possible")->capture_default_str();
  igtl->add_option("--clients", io->clients, "many clients: how many")->check(finite_range(1, 1000))->capture_default_str();
  igtl->add_option("--clients-rate-hz", io->clients_rate_hz, "many clients: send rate")->check(finite_range(0, 1e6, true))->capture_default_str();
  igtl->add_option("--clients-seconds", io->clients_seconds, "many clients: for how long")->check(finite_range(0, 3600, true))->capture_default_str();
  add_common(*igtl, *icommon);
  igtl->callback([io, icommon, &exit_code] {
    conclude("bench igtl", run_igtl_bench(*io), *icommon, exit_code, [&](const json& r) {
      const auto& l = r["ours"]["latency_us"];
      fmt::print("tracking frame to message received, {} at {:.0f} Hz on loopback:\n", io->messages, io->rate_hz);
      fmt::print("  ours       p50 {:7.1f} us  p99 {:7.1f} us  max {:8.1f} us  ({} received)\n", l["p50"].get<double>(), l["p99"].get<double>(),
                 l["max"].get<double>(), l["received"].get<std::size_t>());
      if (r["reference"].contains("latency_us")) {
        const auto& p = r["reference"]["latency_us"];
        fmt::print("  reference  p50 {:7.1f} us  p99 {:7.1f} us  max {:8.1f} us  ({} received)   ours/reference p99 {:.3f}\n",
                   p["p50"].get<double>(), p["p99"].get<double>(), p["max"].get<double>(), p["received"].get<std::size_t>(),
                   r["p99_ratio"].get<double>());
      }
      fmt::print("flood to one client: ours {:.0f} messages/s", r["ours"]["flood_messages_per_s"].get<double>());
      if (r.contains("flood_ratio")) {
        fmt::print(", reference {:.0f} messages/s, ours/reference {:.3f}", r["reference"]["flood_messages_per_s"].get<double>(),
                   r["flood_ratio"].get<double>());
      }
      fmt::print("\n");
      const auto& c = r["ours"]["clients"];
      fmt::print("{} clients at {:.0f} Hz: each received at least {} of {}, worst p99 {:.1f} us, longest send call {:.1f} us\n",
                 c["clients"].get<int>(), c["rate_hz"].get<double>(), c["least_received"].get<std::size_t>(), c["sent"].get<std::size_t>(),
                 c["worst_p99_us"].get<double>(), c["longest_send_call_us"].get<double>());
    });
  });

  auto* go = bench->add_subcommand("goicp", "Go-ICP from random poses against plain ICP from the identity: success rates and times");
  auto c = std::make_shared<GoIcpBench>();
  go->add_option("--model", c->model, "model: a mesh (e.g. tests/data/organ_meshes/Kidney_kidney.vtk) or a point cloud (x y z text with "
                                     "an optional count line, as Go-ICP's demo data; a PLY without faces)")->required();
  go->add_option("--model-points", c->model_points, "sample the surface to about this many points")->check(finite_range(100, 1e8))->capture_default_str();
  go->add_option("--points", c->points, "traced points (at most)")->check(finite_range(6, 1e7))->capture_default_str();
  go->add_option("--trials", c->trials, "random initial poses")->check(finite_range(1, 1e6))->capture_default_str();
  go->add_option("--noise-mm", c->noise_mm, "per-axis noise on the traced points")->check(finite_range(0, 100))->capture_default_str();
  go->add_option("--success-mm", c->success_mm, "a trial succeeds when the TRE over the organ is below this")->check(finite_range(0, 1000, true))->capture_default_str();
  go->add_option("--time-limit-s", c->time_limit_s, "per Go-ICP run")->check(finite_range(0, 86400, true))->capture_default_str();
  go->add_option("--tolerance-mm2", c->tolerance_mm2, "optimality gap per kept point (mm^2) at which the proof stops (0: the paper's, "
                                                     "0.001 on points scaled into [-1, 1]^3)")->check(finite_range(0, 1e6))->capture_default_str();
  go->add_option("--outlier-fraction", c->outlier_fraction, "points Go-ICP may leave out as outliers (0: none; the traced points here have none)")->check(finite_range(0, 0.5))
      ->capture_default_str();
  go->add_option("--basin-mm", c->basin_mm, "the answer's neighbourhood the proof leaves unresolved (0: split down to the finest cubes)")->check(finite_range(0, 1000))
      ->capture_default_str();
  go->add_option("--search-points", c->search_points, "the traced points the bounds are computed on (spread over the tracing)")
      ->capture_default_str();
  go->add_option("--threads", c->threads, "worker threads (1: one core, as the target is stated)")->check(finite_range(1, 1024))->capture_default_str();
  go->add_option("--seed", c->seed, "")->capture_default_str();
  add_common(*go, c->common);
  go->add_option("--data", c->data, "register this data cloud as it lies (Go-ICP's demo: data_bunny.txt to model_bunny.txt), "
                                   "spread to --points, instead of random patches of the model");
  go->add_option("--true", c->truth, "with --data: the true T_model_data (4x4 text), for the answer's error");
  go->callback([c, &exit_code] {
    const bool on_data = !c->data.empty();
    conclude("bench goicp", run_goicp_bench(*c), c->common, exit_code, [&, on_data](const json& r) {
      if (on_data) {
        fmt::print("{} of {} data points against {} model points ({}), {} run(s), {} thread(s): Go-ICP median {:.3f} s, max {:.3f} s, {}, "
                   "RMS {:.4g}{}\n",
                   r["points"].get<std::size_t>(), r["data_points_read"].get<std::size_t>(), r["model_points"].get<std::size_t>(),
                   r["model_kind"].get<std::string>(), r["trials"].get<int>(), r["threads"].get<int>(), r["median_s"].get<double>(),
                   r["max_s"].get<double>(), r["optimal"].get<bool>() ? "bounds met" : "stopped at the time limit", r["rms_mm"].get<double>(),
                   r.contains("error_rms") ? fmt::format(", error against --true {:.4g} (rotation {:.3f} deg)", r["error_rms"].get<double>(),
                                                         r["rotation_error_rad"].get<double>() * 180 / 3.14159265358979)
                                           : "");
        return;
      }
      fmt::print("{} traced points against {} model points ({}), {} trials, {} thread(s); distance field built in {:.2f} s; optimality "
                 "gap {:.2f} mm^2 per point; outliers allowed {:.0f} %; basin {:.1f} mm\n",
                 r["points"].get<std::size_t>(), r["model_points"].get<std::size_t>(),
                 r["model_kind"] == "point_cloud" ? "a point cloud: distances to its points" : "a mesh, sampled", r["trials"].get<int>(), r["threads"].get<int>(),
                 r["field_build_s"].get<double>(), r["tolerance_mm2"].get<double>(), 100 * r["outlier_fraction"].get<double>(),
                 r["basin_mm"].get<double>());
      const auto& g = r["goicp"];
      fmt::print("Go-ICP: success {:.0f} %, bounds met {:.0f} %, time median {:.2f} s, p95 {:.2f} s, max {:.2f} s; the answer returned "
                 "was found after a median {:.2f} s (p95 {:.2f} s)\n",
                 100 * g["success_rate"].get<double>(), 100 * g["optimal_rate"].get<double>(), g["median_s"].get<double>(),
                 g["p95_s"].get<double>(), g["max_s"].get<double>(), g["found_median_s"].get<double>(), g["found_p95_s"].get<double>());
      fmt::print("ICP from the identity: success {:.0f} %, median {:.3f} s\n", 100 * r["icp_from_identity"]["success_rate"].get<double>(),
                 r["icp_from_identity"]["median_s"].get<double>());
    });
  });
}

}  // namespace ignav::cli
