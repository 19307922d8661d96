// SPDX-License-Identifier: BSD-3-Clause
// Monte Carlo evaluation of paired-point registration in the cross-validation design of the
// touch-based registration study: from a pool of candidate points on the anatomy, N are drawn as
// registration fiducials and localised with noise (FLE); the rest are the targets, where the true
// error (TRE) is measured. Per N: FRE, the FLE estimated from FRE, the measured TRE and the
// Fitzpatrick-West-Maurer prediction, over many repetitions. It shows what a teacher wants seen:
// FRE shrinks as N grows only slowly and says nothing about one registration's TRE.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::registration {

struct MonteCarloOptions {
  std::size_t min_points = 5;
  std::size_t max_points = 20;
  std::size_t repetitions = 1000;  ///< per N
  double fle_mm = 0.5;             ///< RMS over the three axes (isotropic Gaussian, sigma = fle / sqrt(3) per axis)
  std::uint32_t seed = 1;
  /// Called with the fraction done (0..1), from the calling thread; return false to stop.
  std::function<bool(double)> progress;
};

struct MonteCarloRow {
  std::size_t points = 0;
  double fre_rms_mm = 0.0;           ///< RMS over repetitions of FRE
  double fle_estimate_rms_mm = 0.0;  ///< RMS over repetitions of sqrt(FRE^2 / (1 - 2/N))
  double tre_rms_mm = 0.0;           ///< RMS over repetitions and held-out targets
  double tre_p95_mm = 0.0;
  double predicted_tre_rms_mm = 0.0;  ///< FWM prediction with the true FLE, RMS over the same targets
  double fre_tre_correlation = 0.0;   ///< Pearson, between one registration's FRE and its mean TRE
};

/// invalid_argument when the pool has fewer than max_points + 1 points (a target must be left),
/// min_points < 3, min > max, no repetitions, a non-finite or negative FLE, or non-finite points.
[[nodiscard]] Result<std::vector<MonteCarloRow>> registration_monte_carlo(std::span<const Eigen::Vector3d> pool, const MonteCarloOptions& options);

}  // namespace ignav::registration
