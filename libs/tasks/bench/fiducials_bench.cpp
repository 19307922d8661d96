// SPDX-License-Identifier: BSD-3-Clause
// Bead detection against ITK in the same run (docs/benchmarks.md): the needle holder's CT at the
// study's size (512 x 512 x 105, sim::needle_holder_ct with every distractor), on one core.
//   Ours:     imaging::detect_beads (two-stage thresholds, components, size and extent filters,
//             the profile-fitted centres) then registration::match_model (labelling and pose).
//   ItkChain: BinaryThreshold at the low threshold, ConnectedComponent (26-connected),
//             RelabelComponent, LabelImageToShapeLabelMap centroids: candidates only, with
//             neither the sub-voxel fit nor the labelling.
// BENCH_SMOKE=1 makes the volume small, for the CI test of the bench script.
#include <cstdlib>

#include <benchmark/benchmark.h>

#include "ignav/imaging/beads.hpp"
#include "ignav/registration/model_match.hpp"
#include "ignav/sim/needle_holder.hpp"
#include "itk_peer.hpp"

namespace {

using namespace ignav;

const sim::NeedleHolderCt& scene() {
  static const sim::NeedleHolderCt ct = [] {
    sim::NeedleHolderCtOptions o;
    const char* smoke = std::getenv("BENCH_SMOKE");
    o.dimensions = smoke && *smoke == '1' ? std::array<std::size_t, 3>{128, 128, 48} : std::array<std::size_t, 3>{512, 512, 105};
    auto made = sim::needle_holder_ct(o);
    if (!made) std::abort();
    return std::move(*made);
  }();
  return ct;
}

void BM_BeadsFound_Ours(benchmark::State& state) {
  const auto& s = scene();
  const auto model = sim::spiral_bead_model();
  imaging::BeadDetectionOptions o;
  o.roi_margin_mm = 60.0;
  std::size_t matched = 0;
  for (auto _ : state) {
    const auto found = imaging::detect_beads(s.ct, o);
    if (!found) {
      state.SkipWithError(found.error().message.c_str());
      return;
    }
    std::vector<Eigen::Vector3d> beads;
    for (const auto& b : found->beads) beads.push_back(b.p_lps_mm);
    const auto match = registration::match_model(beads, model);
    if (!match) {
      state.SkipWithError(match.error().message.c_str());
      return;
    }
    matched = match->matched;
  }
  state.counters["matched"] = static_cast<double>(matched);
}
BENCHMARK(BM_BeadsFound_Ours)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BeadsFound_ItkChain(benchmark::State& state) {
  const auto& s = scene();
  const auto& v = s.ct;
  std::size_t candidates = 0;
  for (auto _ : state) {
    const auto c = peers::itk_bead_centroids(v.voxels.data(), v.dimensions, {v.spacing_mm.x(), v.spacing_mm.y(), v.spacing_mm.z()}, 2000.0f, 1, 64);
    candidates = c.size();
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["candidates"] = static_cast<double>(candidates);
}
BENCHMARK(BM_BeadsFound_ItkChain)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
