// SPDX-License-Identifier: BSD-3-Clause
// DRRs against ITK in the same run (docs/benchmarks.md): a 512 x 512 AP view of a 256^3 CT at 1 mm
// (a body of water with bones: a spine-like column, ribs-like rods and a pelvis-like slab), the
// rays sampled every voxel.
//   Ours / Ours1: xray::render_drr on every core, and on one (tbb::global_control).
//   Itk / Itk1:   itk::RayCastInterpolateImageFunction, one interpolator per thread, on as many.
// Each prints its mean line integral, which must agree. BENCH_SMOKE=1 makes it small.
#include <cstdlib>
#include <numeric>
#include <thread>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "ignav/xray/drr.hpp"
#include "itk_drr_peer.hpp"

namespace {

using namespace ignav;

bool smoke() {
  const char* s = std::getenv("BENCH_SMOKE");
  return s && *s == '1';
}

struct Scene {
  Volume ct;
  xray::AttenuationVolume mu;
  std::vector<float> plain_mu;  ///< unpadded, for ITK
  CarmView view;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene out;
    const std::size_t n = smoke() ? 64 : 256;
    out.ct.dimensions = {n, n, n};
    out.ct.spacing_mm = Eigen::Vector3d::Ones() * (256.0 / static_cast<double>(n));
    out.ct.origin_lps_mm = Eigen::Vector3d::Constant(-127.5);
    out.ct.voxels.assign(n * n * n, -1000.0f);
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t j = 0; j < n; ++j)
        for (std::size_t i = 0; i < n; ++i) {
          const Eigen::Vector3d p = out.ct.T_lps_ijk() * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
          float hu = -1000.0f;
          if (std::hypot(p.x() / 110, p.y() / 80) < 1) hu = 40.0f;
          if (std::hypot(p.x(), p.y() - 40) < 18) hu = 700.0f + 200.0f * static_cast<float>(std::sin(p.z() / 6));
          if (std::abs(std::fmod(p.z() + 200, 30.0) - 15) < 3 && std::hypot(p.x() / 95, p.y() / 65) > 0.9 && std::hypot(p.x() / 110, p.y() / 80) < 1) hu = 900.0f;
          out.ct.voxels[(k * n + j) * n + i] = hu;
        }
    out.mu = *xray::attenuation(out.ct);
    out.plain_mu.resize(out.ct.voxels.size());
    for (std::size_t i = 0; i < out.ct.voxels.size(); ++i) out.plain_mu[i] = 0.02f * std::max(0.0f, 1.0f + out.ct.voxels[i] / 1000.0f);
    StandardViewGeometry g;
    g.size_px = smoke() ? std::array<int, 2>{64, 64} : std::array<int, 2>{512, 512};
    g.pixel_mm = Eigen::Vector2d::Constant(smoke() ? 4.8 : 0.6);
    out.view = standard_view("AP", 0, g);
    return out;
  }();
  return s;
}

double mean(const std::vector<float>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()); }

void ours(benchmark::State& state, int threads) {
  const auto& s = scene();
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  xray::DrrOptions o;
  o.step_mm = 0;  // plane by plane
  double m = 0;
  for (auto _ : state) {
    auto drr = xray::render_drr(s.mu, s.view, Rigid3::Identity(), o);
    if (!drr) {
      state.SkipWithError(drr.error().message.c_str());
      return;
    }
    m = mean(drr->values);
  }
  state.counters["mean"] = m;
}

void itk(benchmark::State& state, int threads) {
  const auto& s = scene();
  const auto& v = s.view;
  // The view in the volume's frame: voxel (0, 0, 0) at the origin (the CT's origin subtracted).
  const Eigen::Vector3d shift = -s.ct.origin_lps_mm;
  const auto a3 = [](const Eigen::Vector3d& p) { return std::array<double, 3>{p.x(), p.y(), p.z()}; };
  double m = 0;
  for (auto _ : state) {
    const auto out = peers::itk_ray_cast_drr(s.plain_mu.data(), s.ct.dimensions, {s.ct.spacing_mm.x(), s.ct.spacing_mm.y(), s.ct.spacing_mm.z()},
                                             a3(v.source_mm + shift), a3(v.detector_origin_mm + shift), a3(v.detector_u), a3(v.detector_v),
                                             {v.pixel_mm.x(), v.pixel_mm.y()}, v.size_px, threads);
    m = mean(out);
  }
  state.counters["mean"] = m;
}

const int kCores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

void BM_Drr_Ours(benchmark::State& state) { ours(state, 0); }
void BM_Drr_Itk(benchmark::State& state) { itk(state, kCores); }
void BM_Drr1_Ours(benchmark::State& state) { ours(state, 1); }
void BM_Drr1_Itk(benchmark::State& state) { itk(state, 1); }
BENCHMARK(BM_Drr_Ours)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Drr_Itk)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Drr1_Ours)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Drr1_Itk)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
