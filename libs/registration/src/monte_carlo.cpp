// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/monte_carlo.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "ignav/registration/paired_point.hpp"

namespace ignav::registration {
namespace {

struct Trial {
  double fre_sq = 0, fle_sq = 0, tre_mean = 0, predicted_sq = 0;
  std::vector<double> tre;  ///< per held-out target
};

/// One repetition, seeded from (seed, N, repetition) so that the result does not depend on threads.
Trial trial(std::span<const Eigen::Vector3d> pool, std::size_t n, std::size_t rep, const MonteCarloOptions& o) {
  std::seed_seq seq{o.seed, static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(rep)};
  std::mt19937 rng(seq);
  std::vector<std::size_t> order(pool.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  std::normal_distribution<double> g(0.0, o.fle_mm / std::sqrt(3.0));
  std::vector<Eigen::Vector3d> fixed, moving, targets;
  for (std::size_t k = 0; k < n; ++k) {
    fixed.push_back(pool[order[k]]);
    moving.push_back(pool[order[k]] + Eigen::Vector3d(g(rng), g(rng), g(rng)));  // the identity, localised with error
  }
  for (std::size_t k = n; k < pool.size(); ++k) targets.push_back(pool[order[k]]);
  Trial t;
  const auto r = register_paired_points(fixed, moving);
  if (!r) {
    t.tre.assign(targets.size(), std::numeric_limits<double>::quiet_NaN());
    return t;
  }
  t.fre_sq = r->fre_mm * r->fre_mm;
  t.fle_sq = r->fle_estimate_mm * r->fle_estimate_mm;
  // Targets: truth is the identity, so TRE is how far the registration moves each one.
  for (const auto& p : targets) t.tre.push_back((r->T_fixed_moving * p - p).norm());
  t.tre_mean = std::accumulate(t.tre.begin(), t.tre.end(), 0.0) / static_cast<double>(t.tre.size());
  const auto predicted = predict_tre_mm(fixed, targets, o.fle_mm);
  if (predicted) {
    for (double p : *predicted) t.predicted_sq += p * p / static_cast<double>(predicted->size());
  }
  return t;
}

}  // namespace

Result<std::vector<MonteCarloRow>> registration_monte_carlo(std::span<const Eigen::Vector3d> pool, const MonteCarloOptions& o) {
  if (o.min_points < 3 || o.min_points > o.max_points) {
    return fail(Errc::invalid_argument, fmt::format("registration points {}..{}: need 3 <= min <= max", o.min_points, o.max_points));
  }
  if (pool.size() < o.max_points + 1) {
    return fail(Errc::invalid_argument, fmt::format("{} candidate points cannot leave a target when {} are drawn; need at least {}", pool.size(),
                                                    o.max_points, o.max_points + 1));
  }
  if (o.repetitions == 0) return fail(Errc::invalid_argument, "repetitions must be at least 1");
  if (!(o.fle_mm >= 0) || !std::isfinite(o.fle_mm)) return fail(Errc::invalid_argument, fmt::format("FLE {} mm must be finite and >= 0", o.fle_mm));
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (!pool[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("candidate point {} is NaN or Inf", i));
  }
  std::vector<MonteCarloRow> rows;
  const std::size_t total = (o.max_points - o.min_points + 1) * o.repetitions;
  std::size_t done = 0;
  for (std::size_t n = o.min_points; n <= o.max_points; ++n) {
    std::vector<Trial> trials(o.repetitions);
    // In chunks, so that progress is reported (and a stop honoured) from this thread.
    const std::size_t chunk = std::max<std::size_t>(1, o.repetitions / 10);
    for (std::size_t begin = 0; begin < o.repetitions; begin += chunk) {
      const std::size_t end = std::min(o.repetitions, begin + chunk);
      tbb::parallel_for(begin, end, [&](std::size_t rep) { trials[rep] = trial(pool, n, rep, o); });
      done += end - begin;
      if (o.progress && !o.progress(static_cast<double>(done) / static_cast<double>(total))) {
        return fail(Errc::invalid_argument, "stopped by the caller");
      }
    }
    MonteCarloRow row;
    row.points = n;
    std::vector<double> all_tre;
    double fre = 0, fle = 0, tre_sq = 0, predicted = 0;
    std::size_t used = 0;
    for (const auto& t : trials) {
      if (t.tre.empty() || std::isnan(t.tre.front())) continue;
      ++used;
      fre += t.fre_sq;
      fle += t.fle_sq;
      predicted += t.predicted_sq;
      for (double e : t.tre) {
        all_tre.push_back(e);
        tre_sq += e * e;
      }
    }
    if (used == 0) return fail(Errc::ill_conditioned, fmt::format("no registration with {} points succeeded: the candidates are degenerate", n));
    row.fre_rms_mm = std::sqrt(fre / static_cast<double>(used));
    row.fle_estimate_rms_mm = std::sqrt(fle / static_cast<double>(used));
    row.predicted_tre_rms_mm = std::sqrt(predicted / static_cast<double>(used));
    row.tre_rms_mm = std::sqrt(tre_sq / static_cast<double>(all_tre.size()));
    std::sort(all_tre.begin(), all_tre.end());
    row.tre_p95_mm = all_tre[static_cast<std::size_t>(0.95 * static_cast<double>(all_tre.size() - 1))];
    // Pearson correlation of FRE and mean TRE across repetitions.
    double mf = 0, mt = 0;
    for (const auto& t : trials) {
      if (t.tre.empty() || std::isnan(t.tre.front())) continue;
      mf += std::sqrt(t.fre_sq) / static_cast<double>(used);
      mt += t.tre_mean / static_cast<double>(used);
    }
    double sff = 0, stt = 0, sft = 0;
    for (const auto& t : trials) {
      if (t.tre.empty() || std::isnan(t.tre.front())) continue;
      const double a = std::sqrt(t.fre_sq) - mf, b = t.tre_mean - mt;
      sff += a * a;
      stt += b * b;
      sft += a * b;
    }
    row.fre_tre_correlation = sff > 0 && stt > 0 ? sft / std::sqrt(sff * stt) : 0.0;
    rows.push_back(row);
  }
  return rows;
}

}  // namespace ignav::registration
