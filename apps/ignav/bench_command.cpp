// SPDX-License-Identifier: BSD-3-Clause
// ignav bench: measurements too long for a Google Benchmark loop.
//   goicp   Go-ICP from random poses against plain ICP, on one core: success rates and times
//   igtl    OpenIGTLink latency, throughput and many clients, against the reference library
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/experiments/goicp_bench.hpp"
#include "ignav/experiments/igtl_bench.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;
using experiments::GoIcpBench;
using experiments::IgtlBenchOptions;

void print_igtl(const json& r, const IgtlBenchOptions& o) {
  const auto& l = r["ours"]["latency_us"];
  fmt::print("tracking frame to message received, {} at {:.0f} Hz on loopback:\n", o.messages, o.rate_hz);
  fmt::print("  ours       p50 {:7.1f} us  p99 {:7.1f} us  max {:8.1f} us  ({} received)\n", l["p50"].get<double>(), l["p99"].get<double>(),
             l["max"].get<double>(), l["received"].get<std::size_t>());
  if (r["reference"].contains("latency_us")) {
    const auto& p = r["reference"]["latency_us"];
    fmt::print("  reference  p50 {:7.1f} us  p99 {:7.1f} us  max {:8.1f} us  ({} received)   ours/reference p99 {:.3f}\n", p["p50"].get<double>(),
               p["p99"].get<double>(), p["max"].get<double>(), p["received"].get<std::size_t>(), r["p99_ratio"].get<double>());
  }
  fmt::print("flood to one client: ours {:.0f} messages/s", r["ours"]["flood_messages_per_s"].get<double>());
  if (r.contains("flood_ratio"))
    fmt::print(", reference {:.0f} messages/s, ours/reference {:.3f}", r["reference"]["flood_messages_per_s"].get<double>(), r["flood_ratio"].get<double>());
  fmt::print("\n");
  const auto& c = r["ours"]["clients"];
  fmt::print("{} clients at {:.0f} Hz: each received at least {} of {}, worst p99 {:.1f} us, longest send call {:.1f} us\n", c["clients"].get<int>(),
             c["rate_hz"].get<double>(), c["least_received"].get<std::size_t>(), c["sent"].get<std::size_t>(), c["worst_p99_us"].get<double>(),
             c["longest_send_call_us"].get<double>());
}

void add_igtl_bench(CLI::App& bench, int& exit_code) {
  auto* igtl = bench.add_subcommand("igtl", "OpenIGTLink on loopback: tracking frame to message latency, flood throughput, many clients");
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
    conclude("bench igtl", experiments::run_igtl_bench(*io), *icommon, exit_code, [&](const json& r) { print_igtl(r, *io); });
  });
}

void print_goicp_on_data(const json& r) {
  fmt::print("{} of {} data points against {} model points ({}), {} run(s), {} thread(s): Go-ICP median {:.3f} s, max {:.3f} s, {}, RMS {:.4g}{}\n",
             r["points"].get<std::size_t>(), r["data_points_read"].get<std::size_t>(), r["model_points"].get<std::size_t>(),
             r["model_kind"].get<std::string>(), r["trials"].get<int>(), r["threads"].get<int>(), r["median_s"].get<double>(), r["max_s"].get<double>(),
             r["optimal"].get<bool>() ? "bounds met" : "stopped at the time limit", r["rms_mm"].get<double>(),
             r.contains("error_rms") ? fmt::format(", error against --true {:.4g} (rotation {:.3f} deg)", r["error_rms"].get<double>(),
                                                   r["rotation_error_rad"].get<double>() * 180 / 3.14159265358979)
                                     : "");
}

void print_goicp_trials(const json& r) {
  fmt::print("{} traced points against {} model points ({}), {} trials, {} thread(s); distance field built in {:.2f} s; optimality "
             "gap {:.2f} mm^2 per point; outliers allowed {:.0f} %; basin {:.1f} mm\n",
             r["points"].get<std::size_t>(), r["model_points"].get<std::size_t>(),
             r["model_kind"] == "point_cloud" ? "a point cloud: distances to its points" : "a mesh, sampled", r["trials"].get<int>(), r["threads"].get<int>(),
             r["field_build_s"].get<double>(), r["tolerance_mm2"].get<double>(), 100 * r["outlier_fraction"].get<double>(), r["basin_mm"].get<double>());
  const auto& g = r["goicp"];
  fmt::print("Go-ICP: success {:.0f} %, bounds met {:.0f} %, time median {:.2f} s, p95 {:.2f} s, max {:.2f} s; the answer returned "
             "was found after a median {:.2f} s (p95 {:.2f} s)\n",
             100 * g["success_rate"].get<double>(), 100 * g["optimal_rate"].get<double>(), g["median_s"].get<double>(), g["p95_s"].get<double>(),
             g["max_s"].get<double>(), g["found_median_s"].get<double>(), g["found_p95_s"].get<double>());
  fmt::print("ICP from the identity: success {:.0f} %, median {:.3f} s\n", 100 * r["icp_from_identity"]["success_rate"].get<double>(),
             r["icp_from_identity"]["median_s"].get<double>());
}

void add_goicp_bench(CLI::App& bench, int& exit_code) {
  auto* go = bench.add_subcommand("goicp", "Go-ICP from random poses against plain ICP from the identity: success rates and times");
  auto c = std::make_shared<GoIcpBench>();
  auto common = std::make_shared<Common>();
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
  add_common(*go, *common);
  go->add_option("--data", c->data, "register this data cloud as it lies (Go-ICP's demo: data_bunny.txt to model_bunny.txt), "
                                   "spread to --points, instead of random patches of the model");
  go->add_option("--true", c->truth, "with --data: the true T_model_data (4x4 text), for the answer's error");
  go->callback([c, common, &exit_code] {
    if (!common->json && !common->quiet) {
      c->on_trial = [](int k, const json& t) {
        const auto icp = t["icp_tre_mm"];
        fmt::print(stderr, "trial {:3}: Go-ICP {:6.2f} s (answer found at {:.2f} s), TRE {:8.3f} mm{}; ICP from identity TRE {}\n", k,
                   t["goicp_s"].get<double>(), t["goicp_found_s"].get<double>(), t["goicp_tre_mm"].get<double>(),
                   t["goicp_optimal"].get<bool>() ? "" : " (time limit)", icp.is_null() ? "failed" : fmt::format("{:.1f} mm", icp.get<double>()));
      };
    }
    const bool on_data = !c->data.empty();
    conclude("bench goicp", experiments::run_goicp_bench(*c), *common, exit_code, [on_data](const json& r) { on_data ? print_goicp_on_data(r) : print_goicp_trials(r); });
  });
}

}  // namespace

void add_bench_command(CLI::App& app, int& exit_code) {
  auto* bench = app.add_subcommand("bench", "measurements against a baseline that are too long for the benchmark binaries");
  bench->require_subcommand(1);
  add_igtl_bench(*bench, exit_code);
  add_goicp_bench(*bench, exit_code);
}

}  // namespace ignav::cli
