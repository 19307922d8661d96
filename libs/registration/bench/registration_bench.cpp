// SPDX-License-Identifier: BSD-3-Clause
// Registration against peers in the same run (docs/benchmarks.md):
//  - paired points: fit_rigid against Eigen::umeyama, 10 to 1000 pairs;
//  - ICP: 300 traced points against the kidney surface sampled to about 175,000 points, point to
//    point from a 4 degree / 4 mm offset, against PCL (its k-d tree reused) and Open3D (which
//    builds its tree per call), 50 iterations each; ours as shipped (point-to-plane, stopping when
//    the RMS settles), and point-to-point with the peers' budget beside it. One thread for ours
//    (PCL is single-threaded). Each reports the final RMS over every traced point to its closest
//    model point, measured the same way for all, and its rotation error.
#include <cmath>
#include <filesystem>
#include <random>

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/registration/icp.hpp"
#include "ignav/registration/paired_point.hpp"
#include "peers.hpp"

namespace {

using namespace ignav;

// ------------------------------------------------------------------------------------------------
// Paired points
// ------------------------------------------------------------------------------------------------

struct Pairs {
  std::vector<Eigen::Vector3d> fixed, moving;
  Eigen::Matrix3Xd F, M;
  Rigid3 T = Rigid3::Identity();
};

Pairs pairs(std::size_t n) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-100, 100);
  std::normal_distribution<double> g(0, 0.2);
  Pairs p;
  p.T.linear() = so3_exp(Eigen::Vector3d(0.3, -0.7, 1.1));
  p.T.translation() = Eigen::Vector3d(20, -5, 60);
  p.F.resize(3, static_cast<Eigen::Index>(n));
  p.M.resize(3, static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d m(u(rng), u(rng), u(rng));
    p.moving.push_back(m);
    p.fixed.push_back(p.T * m + Eigen::Vector3d(g(rng), g(rng), g(rng)));
    p.F.col(static_cast<Eigen::Index>(i)) = p.fixed.back();
    p.M.col(static_cast<Eigen::Index>(i)) = m;
  }
  return p;
}

void BM_PairedPoint_Ours(benchmark::State& state) {
  const Pairs p = pairs(static_cast<std::size_t>(state.range(0)));
  Rigid3 T;
  for (auto _ : state) {
    T = registration::fit_rigid(p.fixed, p.moving);
    benchmark::DoNotOptimize(T);
  }
  if (rotation_angle_rad(T, p.T) > 1e-2) state.SkipWithError("wrong answer");
}
void BM_PairedPoint_EigenUmeyama(benchmark::State& state) {
  const Pairs p = pairs(static_cast<std::size_t>(state.range(0)));
  Eigen::Matrix4d T;
  for (auto _ : state) {
    T = Eigen::umeyama(p.M, p.F, false);
    benchmark::DoNotOptimize(T);
  }
  if ((T.topLeftCorner<3, 3>() - p.T.linear()).norm() > 1e-2) state.SkipWithError("wrong answer");
}
BENCHMARK(BM_PairedPoint_Ours)->Arg(10)->Arg(100)->Arg(1000);
BENCHMARK(BM_PairedPoint_EigenUmeyama)->Arg(10)->Arg(100)->Arg(1000);

// The whole analysis (FRE, residuals, leave-one-out, FLE, moments) for scale; no peer.
void BM_PairedPointAnalysis_Only(benchmark::State& state) {
  const Pairs p = pairs(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(registration::register_paired_points(p.fixed, p.moving));
}
BENCHMARK(BM_PairedPointAnalysis_Only)->Arg(10)->Arg(100);

// ------------------------------------------------------------------------------------------------
// ICP
// ------------------------------------------------------------------------------------------------

constexpr double kSpacing = 0.87;  // about 175,000 samples of the kidney's surface

struct IcpScene {
  Mesh mesh;
  std::unique_ptr<registration::SurfaceModel> model;
  std::vector<Eigen::Vector3d> samples;  ///< the model for the peers: the same points ours searches
  std::vector<Eigen::Vector3d> traced;   ///< 300 points, offset from the model by T_true^-1
  Rigid3 T_true = Rigid3::Identity();    ///< T_model_points
};

const IcpScene& scene() {
  static const IcpScene s = [] {
    IcpScene out;
    auto mesh = io::read_mesh(std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk");
    if (!mesh) std::abort();
    out.mesh = *mesh;
    auto model = registration::SurfaceModel::from_mesh(*mesh, kSpacing);
    if (!model) std::abort();
    out.model = std::make_unique<registration::SurfaceModel>(std::move(*model));
    for (std::size_t i = 0; i < out.model->size(); ++i) out.samples.push_back(out.model->point(i));
    Eigen::Vector3d lo = mesh->points[0], hi = mesh->points[0];
    for (const auto& p : mesh->points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    std::vector<Eigen::Vector3d> side;
    for (const auto& p : mesh->points) {
      if (p.y() < lo.y() + 0.55 * (hi.y() - lo.y())) side.push_back(p);
    }
    std::vector<Eigen::Vector3d> thinned;
    for (double spacing = 4.0; thinned.empty() || thinned.size() > 300; spacing += 0.1) thinned = *registration::downsample(side, spacing);
    out.T_true.linear() = so3_exp(Eigen::Vector3d(1, -2, 1.5).normalized() * 4.0 * std::numbers::pi / 180);
    out.T_true.translation() = Eigen::Vector3d(1, 1, -1).normalized() * 4.0;
    std::mt19937 rng(8);
    std::normal_distribution<double> g(0, 0.3);
    const Rigid3 T_points_model = out.T_true.inverse();
    for (const auto& p : thinned) out.traced.push_back(T_points_model * p + Eigen::Vector3d(g(rng), g(rng), g(rng)));
    return out;
  }();
  return s;
}

constexpr int kIterations = 50;

/// RMS over every traced point, to its closest model sample, after T: the same yardstick for all.
double rms_after(const Eigen::Matrix4d& T) {
  const IcpScene& s = scene();
  double sq = 0;
  for (const auto& p : s.traced) sq += s.model->nearest((T * p.homogeneous()).head<3>()).second;
  return std::sqrt(sq / static_cast<double>(s.traced.size()));
}

void report(benchmark::State& state, const Eigen::Matrix4d& T) {
  Rigid3 R;
  R.matrix() = T;
  state.counters["rms_mm"] = rms_after(T);
  state.counters["rot_err_deg"] = rotation_angle_rad(R, scene().T_true) * 180 / std::numbers::pi;
  state.counters["points"] = static_cast<double>(scene().traced.size());
  state.counters["model_points"] = static_cast<double>(scene().samples.size());
}

/// Ours as a user runs it: the default point-to-plane metric, which reaches the same fit in far
/// fewer iterations than point-to-point, stopping when the RMS settles within 1e-4 mm.
Eigen::Matrix4d ours_once(benchmark::State& state) {
  const auto r = registration::icp(*scene().model, scene().traced, {});
  if (!r) {
    state.SkipWithError(r.error().message.c_str());
    return Eigen::Matrix4d::Identity();
  }
  state.counters["iterations"] = r->iterations;
  return r->T_model_points.matrix();
}

#ifdef IGNAV_BENCH_PCL  // only where PCL is installed (make bench)
void BM_IcpVsPcl_Ours(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  Eigen::Matrix4d T;
  for (auto _ : state) T = ours_once(state);
  report(state, T);
}
void BM_IcpVsPcl_Pcl(benchmark::State& state) {
  peers::PclIcp pcl(scene().samples);
  peers::IcpOutcome r;
  for (auto _ : state) r = pcl.align(scene().traced, kIterations);
  report(state, r.T);
}
BENCHMARK(BM_IcpVsPcl_Ours)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IcpVsPcl_Pcl)->Unit(benchmark::kMillisecond);
#endif
void BM_IcpVsOpen3d_Ours(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  Eigen::Matrix4d T;
  for (auto _ : state) T = ours_once(state);
  report(state, T);
}
void BM_IcpVsOpen3d_Open3d(benchmark::State& state) {
  peers::Open3dIcp o3d(scene().samples);
  peers::IcpOutcome r;
  for (auto _ : state) r = o3d.align(scene().traced, kIterations);
  report(state, r.T);
}
// Ours with the peers' metric and budget (point to point, 50 iterations), for comparison.
void BM_IcpPointToPoint_Only(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  Eigen::Matrix4d T;
  for (auto _ : state) {
    registration::IcpOptions o;
    o.metric = registration::IcpMetric::point_to_point;
    o.max_iterations = kIterations;
    o.tolerance_mm = 1e-6;
    T = registration::icp(*scene().model, scene().traced, o)->T_model_points.matrix();
  }
  report(state, T);
}
// Cold: the model sampled and its tree built inside the timing, as a first registration would.
void BM_IcpCold_Only(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  Eigen::Matrix4d T;
  for (auto _ : state) {
    auto model = registration::SurfaceModel::from_mesh(scene().mesh, kSpacing);
    T = registration::icp(*model, scene().traced, {})->T_model_points.matrix();
  }
  report(state, T);
}
BENCHMARK(BM_IcpVsOpen3d_Ours)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IcpVsOpen3d_Open3d)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IcpPointToPoint_Only)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IcpCold_Only)->Unit(benchmark::kMillisecond);

}  // namespace
