// SPDX-License-Identifier: BSD-3-Clause
// CMA-ES, the covariance matrix adaptation evolution strategy (Hansen's tutorial, "The CMA
// Evolution Strategy: A Tutorial", the (mu/mu_w, lambda) form with rank-one and rank-mu updates
// and cumulative step-size adaptation), written here for the 3D-2D registrations: a global,
// derivative-free search of a few parameters whose objective (a DRR's similarity) is noisy and has
// local optima. The search runs in units of `scale` per parameter around `start`, so a parameter
// in degrees and one in millimetres each start spread by their own scale.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::xray {

struct CmaesOptions {
  int population = 0;           ///< lambda; 0: 4 + floor(3 ln n)
  double sigma = 1.0;           ///< the initial step, in units of scale
  int max_evaluations = 2000;
  double tolerance_x = 1e-3;    ///< stop when every parameter's spread is below this (units of scale)
  double tolerance_f = 1e-9;    ///< stop when the best values of the last 10 generations differ by less
  std::uint32_t seed = 1;
};

struct CmaesResult {
  Eigen::VectorXd x;            ///< the best point seen
  double f = 0.0;
  int evaluations = 0;
  int generations = 0;
  std::string stopped;          ///< "tolerance_x", "tolerance_f" or "max_evaluations"
};

/// Minimises f from start (scale: per parameter, > 0). invalid_argument for sizes that differ, a
/// scale that is not positive, an empty start, or options out of range; f's non-finite values count
/// as +infinity (that candidate loses).
[[nodiscard]] Result<CmaesResult> minimise_cmaes(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& start,
                                                 const Eigen::VectorXd& scale, const CmaesOptions& options = {});

}  // namespace ignav::xray
